#!/usr/bin/env bash
# Installs the Debian 12 packages GimbalLab needs to build, test and run.
# Installs only what is missing; prints nothing when everything is present.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  qt6-base-dev libqt6opengl6-dev qt6-svg-dev qt6-serialport-dev qt6-connectivity-dev libgl-dev
  libqcustomplot-dev
  libvtk9-dev
  libeigen3-dev nlohmann-json3-dev libsqlite3-dev libhdf5-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb xauth libgl1-mesa-dri xfonts-base fonts-dejavu-core
  poppler-utils
  clang-16 libclang-rt-16-dev
  # install and package (resources/packaging, tests/package/test_package.sh)
  dpkg-dev file help2man librsvg2-bin lintian desktop-file-utils appstream python3
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
# Refresh the package lists when they are missing or older than a day.
if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*_Packages' -mtime -1 2>/dev/null | head -1)" ]; then
  "${sudo_cmd[@]}" apt-get update -qq
fi
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
