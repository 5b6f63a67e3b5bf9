#!/usr/bin/env bash
# The Debian package as a lab PC gets it: built by CPack from a configured and built tree,
# unpacked with dpkg-deb -x into a temporary root, and run from another folder with no source
# tree in reach: the CLI lists the protocols of the installed share folder, simulates and
# calibrates a session; the installed app renders a screenshot under Xvfb that must not be
# blank; lintian, desktop-file-validate and appstreamcli validate report no errors.
#
#   tests/package/test_package.sh [BUILD_DIR]      (default build/dev)
# Prints one line per check and "package: N passed, N failed" at the end; exits 1 on a failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
src="$PWD"
build="$(cd "${1:-build/dev}" && pwd)"
start=$(date +%s)
work="$(mktemp -d /tmp/gimballab-package.XXXXXX)"
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
ok() { echo "package: ok: $*"; passed=$((passed + 1)); }
bad() { echo "package: FAILED: $*"; failed=$((failed + 1)); }
finish() {
  echo "package: took $(($(date +%s) - start)) s"
  echo "package: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit $?
}

# --- build the package --------------------------------------------------------------------------
if ! cpack --config "$build/CPackConfig.cmake" -B "$work/out" > "$work/cpack.log" 2>&1; then
  cat "$work/cpack.log"
  bad "cpack could not build the package"
  finish
fi
deb="$(ls "$work"/out/*.deb 2>/dev/null | head -1)"
[ -n "$deb" ] && ok "built $(basename "$deb") ($(du -k "$deb" | cut -f1) KiB)" || { bad "no .deb written"; finish; }
dpkg-deb -I "$deb" > "$work/control.txt"
sed -n 's/^ *\(Depends\|Installed-Size\|Section\|Maintainer\): /package:   \1: /p' "$work/control.txt"
grep -q '^ *Depends:.*libqt6widgets6' "$work/control.txt" && grep -q '^ *Depends:.*qt6-qpa-plugins' "$work/control.txt" \
  && ok "runtime dependencies from dpkg-shlibdeps" || bad "Depends lacks Qt's libraries or its platform plugins"

# --- unpack into a temporary root ---------------------------------------------------------------
root="$work/root"
dpkg-deb -x "$deb" "$root"
for f in usr/bin/gimballab usr/bin/gimballab-cli usr/share/gimballab/protocols/ferraris-gimbal.json \
  usr/share/gimballab/devices/generic-si.json usr/share/applications/org.gimballab.GimbalLab.desktop \
  usr/share/metainfo/org.gimballab.GimbalLab.metainfo.xml usr/share/icons/hicolor/scalable/apps/gimballab.svg \
  usr/share/icons/hicolor/48x48/apps/gimballab.png usr/share/man/man1/gimballab.1.gz \
  usr/share/man/man1/gimballab-cli.1.gz usr/share/bash-completion/completions/gimballab-cli \
  usr/share/doc/gimballab/copyright usr/share/doc/gimballab/ARCHITECTURE.md; do
  [ -e "$root/$f" ] || bad "missing /$f"
done
ok "unpacked $(find "$root" -type f | wc -l) files, $(du -sk "$root" | cut -f1) KiB installed"

# --- the installed CLI, run from another folder without the source tree -------------------------
run="$work/run"
mkdir -p "$run" "$work/home"
cli() {
  (cd "$run" && env -i PATH=/usr/bin:/bin HOME="$work/home" QT_QPA_PLATFORM=offscreen "$root/usr/bin/gimballab-cli" "$@")
}
if cli protocols --json > "$work/protocols.json" 2> "$work/err.txt" &&
  count=$(python3 - "$work/protocols.json" "$root/usr/share/gimballab/protocols" "$src" << 'EOF'
import json, sys, os
j = json.load(open(sys.argv[1]))
share, src = os.path.realpath(sys.argv[2]), os.path.realpath(sys.argv[3])
names = [p["name"] for p in j["protocols"]]
assert "ferraris-gimbal" in names, names
assert any(os.path.realpath(d) == share for d in j["search_path"]), j["search_path"]
assert not any(os.path.realpath(d).startswith(src + "/") for d in j["search_path"]), j["search_path"]
print(len(names))
EOF
); then
  ok "installed CLI lists $count protocols from the installed share folder"
else
  cat "$work/err.txt"
  bad "installed CLI: protocols not found in the installed share folder"
fi
if cli simulate --protocol ferraris-gimbal --imu-errors typical --seed 3 --out s.csv > /dev/null 2> "$work/err.txt" &&
  cli calibrate s.csv --auto --out cal.json --json > "$work/cal.json" 2>> "$work/err.txt" &&
  grep -q '"sections"' "$work/cal.json" && [ -s "$run/cal.json" ]; then
  ok "installed CLI simulates and calibrates a Ferraris session"
else
  cat "$work/err.txt"
  bad "installed CLI: simulate + calibrate"
fi
[ "$(cli --version)" = "$(sed -n 's/^ *Version: //p' "$work/control.txt")" ] && ok "gimballab-cli --version matches the package" ||
  bad "gimballab-cli --version differs from the package version"
(cd "$run" && env -i PATH=/usr/bin:/bin "$root/usr/bin/gimballab" --version > "$work/gv.txt" 2>&1) &&
  grep -q "$(sed -n 's/^ *Version: //p' "$work/control.txt")" "$work/gv.txt" && ok "gimballab --version without a display" ||
  bad "gimballab --version without a display: $(cat "$work/gv.txt")"

# --- the installed app: screenshots under Xvfb, light and dark ---------------------------------
# Not blank: a picture with many distinct colours (a blank or black window has one or two).
# GIMBALLAB_PACKAGE_SCREENSHOT_DIR keeps them (installed-app-light.png, installed-app-dark.png).
shots="${GIMBALLAB_PACKAGE_SCREENSHOT_DIR:-$work}"
mkdir -p "$shots"
for theme in light dark; do
  shot="$shots/installed-app-$theme.png"
  rm -f "$shot"
  if (cd "$run" && env -u GIMBALLAB_RESOURCES -u GIMBALLAB_TEST_DATA HOME="$work/home" XDG_CONFIG_HOME="$work/home/.config" \
    XDG_STATE_HOME="$work/home/.local/state" xvfb-run -a -s "-screen 0 1400x1000x24" "$root/usr/bin/gimballab" \
    --theme "$theme" --screenshot "$shot" --after-ms 1500 > "$work/shot.log" 2>&1) && [ -s "$shot" ]; then
    colours=$(python3 - "$shot" << 'EOF'
import sys, zlib, struct
data = open(sys.argv[1], "rb").read()
pos, idat, w, h, ct = 8, b"", 0, 0, 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, ct = struct.unpack(">IIBB", body[:10])
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
raw = zlib.decompress(idat)
bpp = {2: 3, 6: 4}.get(ct, 4)
stride = w * bpp + 1
seen = set()
for y in range(0, h, 7):
    row = raw[y * stride + 1:(y + 1) * stride]  # filtered bytes: enough to tell variety
    for x in range(0, w * bpp, bpp * 5):
        seen.add(row[x:x + 3])
print(len(seen))
EOF
)
    [ "${colours:-0}" -gt 50 ] && ok "installed app screenshot, $theme theme ($colours colours sampled)" ||
      bad "installed app screenshot, $theme theme, looks blank ($colours colours)"
  else
    cat "$work/shot.log"
    bad "installed app could not render a screenshot ($theme theme)"
  fi
done
[ -s "$work/home/.local/state/gimballab/gimballab.log" ] && ok "installed app wrote its log in the XDG state folder" ||
  bad "installed app wrote no log file"

# --- validators ---------------------------------------------------------------------------------
if desktop-file-validate "$root/usr/share/applications/org.gimballab.GimbalLab.desktop" > "$work/dfv.txt" 2>&1 &&
  ! grep -q 'error:' "$work/dfv.txt"; then
  ok "desktop-file-validate: no errors"
else
  cat "$work/dfv.txt"
  bad "desktop-file-validate"
fi
if appstreamcli validate --no-net "$root/usr/share/metainfo/org.gimballab.GimbalLab.metainfo.xml" > "$work/as.txt" 2>&1; then
  ok "appstreamcli validate: $(tail -1 "$work/as.txt" | sed 's/^[^A-Za-z]*//')"
else
  cat "$work/as.txt"
  bad "appstreamcli validate"
fi
lintian --tag-display-limit 0 "$deb" > "$work/lintian.txt" 2>&1
sed 's/^/package:   lintian: /' "$work/lintian.txt"
if grep -q '^E:' "$work/lintian.txt"; then
  bad "lintian reports errors"
else
  ok "lintian: no errors ($(grep -c '^W:' "$work/lintian.txt") warnings)"
fi
finish
