#!/usr/bin/env bash
# Builds the libFuzzer targets with clang in their own build directory and runs each for a
# while on a seed corpus made from the shared real data.
#   tests/fuzz/run_fuzz.sh [SECONDS_PER_TARGET]   (default 20)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${GIMBALLAB_FUZZ_BUILD:-$root/build-fuzz}"
data="${GIMBALLAB_SHARED_DATA:-$root/../shared/data}"
seconds="${1:-20}"
jobs="${GIMBALLAB_JOBS:-2}"

# std::expected (core/result.hpp) needs clang >= 16 with libstdc++ 12 (conditionally trivial
# destructors); Debian 12 ships clang-16 / libclang-rt-16-dev next to its default clang 14.
cxx=""
for c in clang++-19 clang++-18 clang++-17 clang++-16 clang++; do
  if command -v "$c" >/dev/null && [ "$("$c" -dumpversion | cut -d. -f1)" -ge 16 ]; then cxx="$c"; break; fi
done
if [ -z "$cxx" ]; then
  echo "error: fuzzing needs clang >= 16 (apt-get install clang-16 libclang-rt-16-dev)" >&2
  exit 1
fi
cc="${cxx/clang++/clang}"
flags="-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer"
# libstdc++ 12 only offers std::expected when __cpp_concepts >= 202002L, which clang 16 does
# not announce although it implements what <expected> uses.
if "$cxx" -std=c++2b -dM -E -x c++ /dev/null | grep -q "__cpp_concepts 2019"; then
  flags="$flags -Wno-macro-redefined -D__cpp_concepts=202002L"
fi

mkdir -p "$build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGIMBALLAB_GUI=OFF -DGIMBALLAB_BENCH=OFF -DGIMBALLAB_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="$flags" >"$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
nice ninja -C "$build" -j"$jobs" fuzz_nilspod fuzz_csv

corpus="$build/corpus"
mkdir -p "$corpus/nilspod" "$corpus/csv"
find "$data/nilspod" -name '*.bin' -exec cp -f {} "$corpus/nilspod/" \;
# Short CSV seeds: the first 4 KiB of every CSV (libFuzzer mutates small inputs best). The
# first byte of a CSV input selects the read options (see fuzz_csv.cpp).
i=0
for f in $(find "$data" -name '*.csv'); do
  for mode in 0 3 5; do
    printf "\\$(printf '%03o' "$mode")" >"$corpus/csv/seed_${i}_${mode}.csv"
    head -c 4096 "$f" >>"$corpus/csv/seed_${i}_${mode}.csv"
  done
  i=$((i + 1))
done

status=0
for target in fuzz_nilspod fuzz_csv; do
  case $target in fuzz_nilspod) c="$corpus/nilspod" ;; *) c="$corpus/csv" ;; esac
  mkdir -p "$build/artifacts/$target"
  echo "== $target: ${seconds} s"
  if ! "$build/tests/fuzz/$target" "$c" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
      -artifact_prefix="$build/artifacts/$target/" -print_final_stats=1 2>"$build/$target.log"; then
    echo "$target FAILED, see $build/$target.log and $build/artifacts/$target/"
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::new_units_added|Done [0-9]+ runs" "$build/$target.log" || true
done
exit $status
