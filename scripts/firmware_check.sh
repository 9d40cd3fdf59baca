#!/usr/bin/env bash
# The firmware's emulator check (issue 35): `flexlink firmware` of paper case 3 for the
# Cortex-M4F and the Cortex-M7, in f32 and in f64, each replaying a `flexlink run` of the
# scenario under QEMU (mps2-an386, mps2-an500); every line it prints must equal the host
# core's (expected_output.txt, the same precision and rounding) byte for byte.
#
#   scripts/firmware_check.sh [FLEXLINK]     # default target/release/flexlink
#
# Needs the Rust target thumbv7em-none-eabihf and qemu-system-arm. About 3 minutes here
# (the f64 replay on the M4F, in software floating point, is most of it).
set -euo pipefail
cd "$(dirname "$0")/.."
flexlink=${1:-target/release/flexlink}
work=target/firmware-check
rm -rf "$work"
mkdir -p "$work"
"$flexlink" run scenarios/paper_case3.toml --out "$work/run" >/dev/null
for combo in cortex-m4f:mps2-an386:cortex-m4 cortex-m7:mps2-an500:cortex-m7; do
    IFS=: read -r target machine cpu <<<"$combo"
    for precision in f32 f64; do
        project="$work/$target-$precision"
        "$flexlink" firmware scenarios/paper_case3.toml --target "$target" \
            --precision "$precision" --replay "$work/run/trajectory.csv" --out "$project" >/dev/null
        # One target folder for all four (the dependencies build once); each ELF is run
        # before the next build replaces it.
        (cd "$project" && CARGO_TARGET_DIR=../target cargo build --release --locked --quiet)
        elf="$work/target/thumbv7em-none-eabihf/release/flexlink-firmware"
        start=$(date +%s)
        timeout 300 qemu-system-arm -M "$machine" -cpu "$cpu" -nographic \
            -semihosting-config enable=on,target=native -kernel "$elf" >"$project/qemu.txt"
        if ! cmp -s "$project/qemu.txt" "$project/expected_output.txt"; then
            echo "error: $target $precision under QEMU differs from the host core:" >&2
            diff "$project/expected_output.txt" "$project/qemu.txt" | head -5 >&2
            exit 1
        fi
        echo "firmware: $target $precision: $(wc -l <"$project/qemu.txt") commands under QEMU ($machine) equal the host core's ($(($(date +%s) - start)) s)"
    done
done
