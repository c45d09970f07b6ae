#!/usr/bin/env bash
# Build the libFuzzer target: the firmware core + host HAL + fuzz_protocol.c,
# with AddressSanitizer and UndefinedBehaviorSanitizer (any UB report aborts).
#
#   firmware/fuzz/build.sh [OUT]        -> OUT (default build/fuzz/fuzz_protocol)
#   CC=clang-14 firmware/fuzz/build.sh  to pick the compiler
#
# Then run it, e.g. (what benchmarks/fuzz_firmware.py does):
#   build/fuzz/fuzz_protocol -runs=1000000 -max_total_time=1200 -timeout=10 \
#       -dict=firmware/fuzz/protocol.dict build/fuzz/corpus firmware/fuzz/corpus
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
