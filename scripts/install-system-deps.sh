#!/usr/bin/env bash
# Open3D's shared-library dependencies (libEGL too: Open3D 0.20 links it even on the CPU), and Debian's
# Chromium, which the viewer's test opens headless (tests/service/test_viewer.py; about 30 s to install).
# Installs with apt only what is missing, so it is a no-op on a prepared machine; the container image
# does not run it.
set -euo pipefail
missing=()
for pkg in libusb-1.0-0 libgl1 libegl1 libgomp1 chromium; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "the tests need ${missing[*]}; install them with: sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
