#!/usr/bin/env bash
# scripts/dist.sh OUT_DIR: everything a user downloads, built on this Linux machine.
#
#   OUT_DIR/flexlink-*.whl                     abi3 wheel (CPython >= 3.9), manylinux2014 x86-64
#   OUT_DIR/linux-x86_64/flexlink              the CLI, glibc >= 2.17, FMI and C libraries inside
#   OUT_DIR/windows-x86_64/flexlink.exe        the CLI for Windows x86-64, libraries inside
#   OUT_DIR/windows-x86_64/sdk/                include/flexlink.h, lib/flexlink.dll, lib/libflexlink.dll.a
#   OUT_DIR/fmu/flexlink_{plant,controller}.fmu  paper case 3, binaries/linux64 and binaries/win64
#
# Linux artifacts are linked by zig against glibc 2.17 (maturin --zig, cargo-zigbuild);
# Windows ones cross-built with the x86_64-pc-windows-gnu target and MinGW-w64. The
# tools come from PyPI into target/dist-tools; the Rust target with rustup and MinGW-w64
# from Debian (`apt-get install gcc-mingw-w64-x86-64`) must be there already, or the
# Windows artifacts are skipped with one line saying why (and the FMUs carry linux64).
# OUT_DIR appears whole or not at all. The builds stay in target/ (the zig-linked ones
# in target/dist-linux and target/dist-wheel), so a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ $# -ne 1 ] || [ -z "$1" ]; then
    echo "usage: scripts/dist.sh OUT_DIR" >&2
    exit 2
fi
out=$1
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ] && [ ! -e "$out/.flexlink-dist" ]; then
    echo "error: $out exists and is not a flexlink dist directory: choose another OUT_DIR" >&2
    exit 2
fi
stage="$out.partial.$$"
rm -rf "$stage"
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/linux-x86_64" "$stage/fmu"

# The build tools, pinned, in a virtual environment of their own (reused by later runs).
tools=target/dist-tools
if [ ! -x "$tools/bin/cargo-zigbuild" ]; then
    python3 -m venv "$tools"
    "$tools/bin/pip" install -q --upgrade pip
    "$tools/bin/pip" install -q maturin==1.16.0 ziglang==0.17.1 cargo-zigbuild==0.24.1
fi
export PATH="$PWD/$tools/bin:$PATH"

# Windows: the CLI, the C library and the FMI library, in one build of the core.
win=x86_64-pc-windows-gnu
windows=yes
if ! rustup target list --installed 2>/dev/null | grep -qx "$win"; then
    windows="no Rust target $win (rustup target add $win)"
elif ! command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1; then
    windows="no MinGW-w64 (apt-get install gcc-mingw-w64-x86-64)"
fi
if [ "$windows" = yes ]; then
    # The three together, so that the second build (the CLI that embeds the libraries,
    # with no nested build of the core) finds every dependency built with its features.
    cargo build --release --locked --target "$win" -p flexlink-capi -p flexlink-fmi -p flexlink-cli
    FLEXLINK_PREBUILT_LIBS="$PWD/target/$win/release" \
        cargo build --release --locked --target "$win" -p flexlink-cli --features fmu,sdk
    mkdir -p "$stage/windows-x86_64"
    cp "target/$win/release/flexlink.exe" "$stage/windows-x86_64/"
    windows_libs="$PWD/target/$win/release"
else
    echo "dist: windows-x86_64 skipped: $windows"
    windows_libs=
fi

# Linux: the C and FMI libraries, then the CLI that embeds them (and the Windows DLLs),
# all against glibc 2.17. In a target directory of their own: zig links the build
# scripts too, and sharing target/release's would rebuild them for every other build.
linux=x86_64-unknown-linux-gnu
export CARGO_TARGET_DIR="$PWD/target/dist-linux"
cargo zigbuild --release --locked --target "$linux.2.17" -p flexlink-capi -p flexlink-fmi -p flexlink-cli
FLEXLINK_PREBUILT_LIBS="$CARGO_TARGET_DIR/$linux/release" FLEXLINK_WINDOWS_LIBS="$windows_libs" \
    cargo zigbuild --release --locked --target "$linux.2.17" -p flexlink-cli --features fmu,sdk
cp "$CARGO_TARGET_DIR/$linux/release/flexlink" "$stage/linux-x86_64/"

# The wheel: abi3, manylinux2014 (glibc 2.17), no compiler needed to install it.
# Its own target directory again: maturin's zig wrapper is not cargo-zigbuild's.
CARGO_TARGET_DIR="$PWD/target/dist-wheel" maturin build --release --locked --zig --compatibility manylinux2014 --target "$linux" \
    -m python/Cargo.toml --out "$stage" --quiet

# What the CLI writes with what it carries: the units and the Windows SDK.
cli="$stage/linux-x86_64/flexlink"
if [ "$windows" = yes ]; then
    "$cli" fmu --platform linux64,win64 --out "$stage/fmu" >/dev/null
    "$cli" sdk --platform windows --out "$stage/windows-x86_64/sdk" >/dev/null
else
    "$cli" fmu --out "$stage/fmu" >/dev/null
fi

touch "$stage/.flexlink-dist"
rm -rf "$out"
mv "$stage" "$out"
trap - EXIT
echo "dist: wrote $out:"
(cd "$out" && find . -type f ! -name .flexlink-dist | sort | sed 's|^\./|  |')
