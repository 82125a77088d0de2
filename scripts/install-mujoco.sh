#!/usr/bin/env bash
# Install the MuJoCo C library (3.17.0) that mujoco-rs =7.0.0 links against.
#
# The library and headers come from the PyPI wheel `mujoco==3.17.0` (SPEC §1): we download the
# wheel with pip (no dependencies, binary only), check the library's SHA-256, and install
#   PREFIX/lib/libmujoco.so.3.17.0, the libmujoco.so symlink, PREFIX/include/mujoco/*.h and
#   PREFIX/lib/pkgconfig/mujoco.pc
# so that `cargo build` finds it through pkg-config with no environment variables.
#
# Usage:  scripts/install-mujoco.sh [PREFIX]      (default PREFIX: /usr/local)
#
# Idempotent: if PREFIX already holds the pinned library with the right checksum, it does nothing.
# Without root, pass a prefix you own (e.g. "$HOME/.local") and export, before building:
#   export PKG_CONFIG_PATH="$PREFIX/lib/pkgconfig:$PKG_CONFIG_PATH"
#   export RUSTFLAGS="-C link-arg=-Wl,-rpath,$PREFIX/lib"     # so binaries find the library
set -euo pipefail

VERSION=3.17.0
LIB_SHA256=23496b023ee80fb61ab71167e94bc649f9941710fde96b18bb8204fb332523ad
PREFIX=${1:-/usr/local}
LIBDIR="$PREFIX/lib"
INCDIR="$PREFIX/include"
LIB="$LIBDIR/libmujoco.so.$VERSION"

die() { echo "install-mujoco: error: $*" >&2; exit 1; }

sha_ok() { [ -f "$1" ] && [ "$(sha256sum "$1" | cut -d' ' -f1)" = "$LIB_SHA256" ]; }

if sha_ok "$LIB" && [ -L "$LIBDIR/libmujoco.so" ] && [ -f "$LIBDIR/pkgconfig/mujoco.pc" ] \
    && [ -f "$INCDIR/mujoco/mujoco.h" ]; then
    echo "install-mujoco: MuJoCo $VERSION already installed in $PREFIX"
    exit 0
fi

command -v python3 >/dev/null || die "python3 is needed to download the mujoco wheel"
mkdir -p "$LIBDIR/pkgconfig" "$INCDIR" 2>/dev/null \
    || die "cannot create $LIBDIR or $INCDIR (not writable?); pass a prefix you own, e.g. $0 \"\$HOME/.local\""
[ -w "$LIBDIR" ] || die "$LIBDIR is not writable; pass a prefix you own, e.g. $0 \"\$HOME/.local\""

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "install-mujoco: downloading the mujoco==$VERSION wheel from PyPI"
if ! python3 -m pip download --quiet --no-deps --only-binary=:all: "mujoco==$VERSION" -d "$work" >"$work/pip.log" 2>&1; then
    cat "$work/pip.log" >&2
    die "pip could not download mujoco==$VERSION (no access to PyPI?)"
fi
wheel=$(ls "$work"/mujoco-"$VERSION"-*.whl 2>/dev/null | head -n1)
[ -n "$wheel" ] || die "pip succeeded but no mujoco-$VERSION wheel is in $work"

python3 - "$wheel" "$work/x" <<'PY' || die "could not unpack $wheel"
import sys, zipfile
wheel, dest = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z:
    names = [n for n in z.namelist()
             if n == "mujoco/libmujoco.so.3.17.0" or n.startswith("mujoco/include/mujoco/")]
    if "mujoco/libmujoco.so.3.17.0" not in names:
        sys.exit("the wheel holds no mujoco/libmujoco.so.3.17.0")
    for n in names:
        z.extract(n, dest)
PY

sha_ok "$work/x/mujoco/libmujoco.so.$VERSION" \
    || die "checksum mismatch for libmujoco.so.$VERSION (expected $LIB_SHA256)"

install -m 0755 "$work/x/mujoco/libmujoco.so.$VERSION" "$LIB.tmp"
mv -f "$LIB.tmp" "$LIB"
ln -sfn "libmujoco.so.$VERSION" "$LIBDIR/libmujoco.so"
rm -rf "$INCDIR/mujoco.tmp"
cp -r "$work/x/mujoco/include/mujoco" "$INCDIR/mujoco.tmp"
rm -rf "$INCDIR/mujoco"
mv "$INCDIR/mujoco.tmp" "$INCDIR/mujoco"
cat >"$LIBDIR/pkgconfig/mujoco.pc.tmp" <<PC
prefix=$PREFIX
libdir=\${prefix}/lib
includedir=\${prefix}/include

Name: mujoco
Description: MuJoCo physics engine (from the PyPI wheel mujoco==$VERSION)
Version: $VERSION
Libs: -L\${libdir} -lmujoco
Cflags: -I\${includedir}
PC
mv -f "$LIBDIR/pkgconfig/mujoco.pc.tmp" "$LIBDIR/pkgconfig/mujoco.pc"

if [ "$(id -u)" = 0 ] && command -v ldconfig >/dev/null; then
    ldconfig
fi
echo "install-mujoco: installed MuJoCo $VERSION into $PREFIX"
case "$PREFIX" in
    /usr|/usr/local) ;;
    *) echo "install-mujoco: for a custom prefix, export before building:"
       echo "  export PKG_CONFIG_PATH=\"$LIBDIR/pkgconfig:\${PKG_CONFIG_PATH:-}\""
       echo "  export RUSTFLAGS=\"-C link-arg=-Wl,-rpath,$LIBDIR\"" ;;
esac
