#!/usr/bin/env bash
# Installs what is missing, builds GimbalLab (release) and starts it with the simulated gimbal.
# Without a display it renders the window under Xvfb to a PNG and says where it is.
set -euo pipefail
cd "$(dirname "$0")"
./install-deps.sh
cmake --preset release > /dev/null
cmake --build --preset release --target gimballab gimballab-cli
app=build/release/app/gimballab
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec "$app" --source simulator "$@"
fi
shot="$PWD/build/release/gimballab-screenshot.png"
echo "No display found: rendering the window under Xvfb instead."
xvfb-run -a -s "-screen 0 1280x1024x24" "$app" --source simulator --screenshot "$shot" --after-ms 2000 "$@"
echo "Screenshot: $shot"
