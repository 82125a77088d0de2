#!/usr/bin/env bash
# Prepares a fresh Debian machine for snn4hrl: the system packages it needs (pkg-config, the
# DejaVu font for plot labels, python3 + pip to fetch MuJoCo, EGL and Mesa for headless frames,
# ffmpeg to encode videos, headless Chromium for the tests' check of the HTML reports), then
# MuJoCo 3.17.0 itself.
#
# Usage: scripts/setup.sh [MUJOCO_PREFIX]
#   As root the default prefix is /usr/local (found by pkg-config with no environment).
#   Without root, missing system packages are reported (not installed) and MuJoCo goes into the
#   prefix you pass (the Makefile passes ./.mujoco and sets PKG_CONFIG_PATH and an rpath).
# Idempotent: a second run installs nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
command -v python3 >/dev/null 2>&1 || missing+=(python3)
python3 -m pip --version >/dev/null 2>&1 || missing+=(python3-pip)
[ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || missing+=(fonts-dejavu-core)
# Headless frames (the Python package's render_mode="rgb_array"): EGL and Mesa's software GL.
for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
# Videos (`snn4hrl video`): H.264 MP4 through Debian's ffmpeg, without what it only recommends
# (VA-API, Vulkan and speech-recognition packages: 107 packages against 94).
lean=()
command -v ffmpeg >/dev/null 2>&1 && command -v ffprobe >/dev/null 2>&1 || lean+=(ffmpeg)
# The tests' check of report.html in a real browser: headless Chromium (11 packages beside ffmpeg's).
command -v chromium >/dev/null 2>&1 || lean+=(chromium)
if [ ${#missing[@]} -gt 0 ] || [ ${#lean[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then
        echo "setup: installing $(echo "${missing[@]}" "${lean[@]}")"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -q >/dev/null
        [ ${#missing[@]} -eq 0 ] || apt-get install -y -q "${missing[@]}" >/dev/null
        [ ${#lean[@]} -eq 0 ] || apt-get install -y -q --no-install-recommends "${lean[@]}" >/dev/null
    else
        echo "setup: error: missing system packages: $(echo "${missing[@]}" "${lean[@]}") (install them with apt-get as root)" >&2
        exit 1
    fi
fi

if [ "$(id -u)" = 0 ]; then default_prefix=/usr/local; else default_prefix="$PWD/.mujoco"; fi
scripts/install-mujoco.sh "${1:-$default_prefix}"
