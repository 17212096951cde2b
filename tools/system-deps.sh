#!/usr/bin/env bash
# Install the Debian packages the test suite needs, only those that are missing (idempotent):
#   chromium                          the replay and live-view browser tests (Playwright drives it)
#   libegl1 libegl-mesa0              offscreen OpenGL for `legsim video`
#   gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
#                                     the Cortex-M4F build and the PIL run of `legsim export pil`
# Uses sudo only when not root; says in one line what it could not install, and fails then.
set -uo pipefail
wanted=(chromium libegl1 libegl-mesa0 gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm "$@")
missing=()
for pkg in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "system-deps: need the Debian packages ${missing[*]} and this machine has no apt-get: install them by hand" >&2
  exit 1
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "system-deps: need the Debian packages ${missing[*]}: run as root or install sudo" >&2
    exit 1
  fi
  sudo=sudo
fi
echo "system-deps: installing ${missing[*]} (apt-get)"
if ! { $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >/tmp/legsim-system-deps.log 2>&1; then
  echo "system-deps: apt-get could not install ${missing[*]} (log: /tmp/legsim-system-deps.log)" >&2
  exit 1
fi
