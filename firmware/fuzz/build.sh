#!/usr/bin/env bash
# Build the libFuzzer target: the firmware core + host HAL + fuzz_protocol.c,
# with AddressSanitizer and UndefinedBehaviorSanitizer (any UB report aborts).
#
#   firmware/fuzz/build.sh [OUT]        -> OUT (default build/fuzz/fuzz_protocol)
#   CC=clang-14 firmware/fuzz/build.sh  to pick the compiler
#
# Then run it with benchmarks/fuzz_firmware.py, which also writes the dictionary
# (the firmware's declared command words and setting keys plus extra.dict), e.g.
#   python benchmarks/fuzz_firmware.py --runs 1000000 --keep build/fuzz/work
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
out=${1:-$root/build/fuzz/fuzz_protocol}
cc=${CC:-clang}
mkdir -p "$(dirname "$out")"
srcs=()
for f in "$root"/firmware/src/*.c; do srcs+=("$f"); done
srcs+=("$root/firmware/hal/host/hal_host.c" "$root/firmware/fuzz/fuzz_protocol.c")
"$cc" -g -O1 -std=c11 -Wall -Wextra \
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
    -fno-omit-frame-pointer \
    -I"$root/firmware/include" -I"$root/firmware/hal/host" \
    "${srcs[@]}" -o "$out.tmp"
mv "$out.tmp" "$out"
echo "$out"
