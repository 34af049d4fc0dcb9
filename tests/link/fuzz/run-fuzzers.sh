#!/usr/bin/env bash
# Builds the MAVLink and NMEA reader fuzzers with clang (libFuzzer + ASan + UBSan) in a
# separate build directory and runs each for a bounded time from a generated seed corpus.
#   TVP_FUZZ_SECONDS   seconds per fuzzer (default 30)
#   TVP_FUZZ_BUILD_DIR build directory (default <repo>/build/fuzz)
#   CLANGXX / CLANG    compilers (default clang++-14 / clang-14)
# Exit status is non-zero if a fuzzer finds a crash, leak or undefined behaviour.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
build="${TVP_FUZZ_BUILD_DIR:-$repo/build/fuzz}"
seconds="${TVP_FUZZ_SECONDS:-30}"
cxx="${CLANGXX:-clang++-14}"
cc="${CLANG:-clang-14}"
command -v "$cxx" >/dev/null || { echo "run-fuzzers: $cxx not found (Debian: apt-get install clang-14 libclang-rt-14-dev)"; exit 1; }

san="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g"
extra=()
[[ -n "${TVP_MAVLINK_PYTHON:-}" ]] && extra+=("-DTVP_MAVLINK_PYTHON=$TVP_MAVLINK_PYTHON")
cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_C_FLAGS="$san" -DCMAKE_CXX_FLAGS="$san" \
  -DTVP_BUILD_FUZZERS=ON -DTVP_BUILD_BENCHMARKS=OFF -DBUILD_TESTING=ON "${extra[@]}" >"$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 --target fuzz_mavlink_reader fuzz_nmea_reader tvp_link_fuzz_seeds

fuzz="$build/tests/link/fuzz"
corpus="$build/fuzz-corpus"
rm -rf "$corpus"
"$fuzz/tvp_link_fuzz_seeds" "$corpus/mavlink" "$corpus/nmea"
status=0
for target in mavlink nmea; do
  echo "== fuzz_${target}_reader for ${seconds}s"
  mkdir -p "$corpus/$target-new"
  if ! "$fuzz/fuzz_${target}_reader" -max_total_time="$seconds" -max_len=4096 -print_final_stats=1 \
      -artifact_prefix="$build/crash-$target-" "$corpus/$target-new" "$corpus/$target" 2>"$build/fuzz-$target.log"; then
    tail -n 60 "$build/fuzz-$target.log"
    echo "run-fuzzers: fuzz_${target}_reader FAILED (artifact in $build/crash-$target-*)"
    status=1
  else
    grep -E "^stat::number_of_executed_units|^Done" "$build/fuzz-$target.log" || true
  fi
done
exit $status
