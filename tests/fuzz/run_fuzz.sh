#!/usr/bin/env bash
# Builds the libFuzzer targets of the `asan` preset (clang 16, address and undefined-behaviour
# sanitizers; the same build whose tests ./test.sh runs) and runs each one for a bounded time on
# a seed corpus: the real recordings when present, the seeds committed in
# tests/fuzz/corpus/<target>/, the bundled device profiles, protocols and lessons, imucal's
# example calibration, a few inline seeds, and a session file and a BROAD trial written by
# fuzz_session and fuzz_broad themselves.
#   tests/fuzz/run_fuzz.sh [SECONDS_PER_TARGET]   (default 12)
# Environment: GIMBALLAB_FUZZ_BUILD (build directory, default <repo>/build/asan),
# GIMBALLAB_SHARED_DATA (real recordings, default <repo>/tests/data; optional: without it the
# other seeds are used), GIMBALLAB_JOBS (build jobs, default 2).
# Prints one summary line "fuzz: ..." and exits non-zero when a target crashed, leaked, hung
# or could not be built.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${GIMBALLAB_FUZZ_BUILD:-$root/build/asan}"
data="${GIMBALLAB_SHARED_DATA:-$root/tests/data}"
seconds="${1:-12}"
jobs="${GIMBALLAB_JOBS:-2}"
targets=(fuzz_nilspod fuzz_csv fuzz_session fuzz_device_lines fuzz_device_profile fuzz_calibration
  fuzz_protocol fuzz_lessons fuzz_sections fuzz_broad fuzz_nilspod_ble)

# std::expected (core/result.hpp) needs clang >= 16 with libstdc++ 12; Debian 12 ships clang-16
# and libclang-rt-16-dev next to its default clang 14 (install-deps.sh installs them).
if ! command -v clang++-16 >/dev/null; then
  echo "fuzz: FAILED: needs clang 16 (apt-get install clang-16 libclang-rt-16-dev)" >&2
  exit 1
fi

# ccache (picked up by the top-level CMakeLists.txt) shares objects between clones.
export CCACHE_BASEDIR="$root"
start=$(date +%s)
mkdir -p "$build"
if ! (cd "$root" && cmake --preset asan -B "$build") >"$build/configure.log" 2>&1; then
  cat "$build/configure.log"
  echo "fuzz: FAILED: configure (see $build/configure.log)"
  exit 1
fi
if ! nice ninja -C "$build" -j"$jobs" "${targets[@]}" >"$build/build.log" 2>&1; then
  tail -n 60 "$build/build.log"
  echo "fuzz: FAILED: build (see $build/build.log)"
  exit 1
fi
built=$(date +%s)

corpus="$build/corpus"
for t in "${targets[@]}"; do mkdir -p "$corpus/$t"; done
# The first byte of a CSV input selects the read options (see fuzz_csv.cpp).
printf '\000t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,0,9.81,0,0,0\n0.01,0.1,0,9.8,0.01,0,0\n' \
  >"$corpus/fuzz_csv/inline_0.csv"
printf '\001acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0;0;1;0;0;0\n1,2,3,4,5,6\n' >"$corpus/fuzz_csv/inline_1.csv"
# Seeds kept in the repository (one folder per target) and the bundled device profiles.
for t in "${targets[@]}"; do
  if compgen -G "$here/corpus/$t/*" >/dev/null; then cp -f "$here/corpus/$t"/* "$corpus/$t/"; fi
done
cp -f "$root"/resources/devices/*.json "$corpus/fuzz_device_profile/" 2>/dev/null || true
cp -f "$root"/resources/protocols/*.json "$corpus/fuzz_protocol/" 2>/dev/null || true
cp -f "$root"/resources/lessons/*.json "$corpus/fuzz_lessons/" 2>/dev/null || true
cp -f "$root"/tests/data/imucal/example_cal.json "$corpus/fuzz_calibration/" 2>/dev/null || true
if [ -d "$data" ]; then
  find "$data" -name '*.bin' -size -2M -exec cp -f {} "$corpus/fuzz_nilspod/" \;
  # Short CSV seeds: the first 4 KiB of every CSV (libFuzzer mutates small inputs best).
  i=0
  while IFS= read -r -d '' f; do
    for mode in 0 3 5; do
      printf "\\$(printf '%03o' "$mode")" >"$corpus/fuzz_csv/seed_${i}_${mode}.csv"
      head -c 4096 "$f" >>"$corpus/fuzz_csv/seed_${i}_${mode}.csv"
    done
    i=$((i + 1))
  done < <(find "$data" -name '*.csv' -print0 | sort -z)
  # Device lines from real recordings: NilsPod exports (t in s, gyr, acc) become
  # t_ms,ax,ay,az,gx,gy,gz; the first byte (see fuzz_device_lines.cpp) selects SI units at
  # 102.4 Hz and a piece size.
  i=0
  while IFS= read -r -d '' f; do
    header="$(head -n 1 "$f")"
    if [[ "$header" == t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z* ]]; then
      for mode in 50 59; do
        out="$corpus/fuzz_device_lines/real_${i}_${mode}.txt"
        printf "\\$(printf '%03o' "$mode")" >"$out"
        LC_ALL=C awk -F, 'NR > 1 && NR <= 300 { printf "%.3f,%s,%s,%s,%s,%s,%s\n", $1 * 1000, $5, $6, $7, $2, $3, $4 }' \
          "$f" >>"$out"
      done
      i=$((i + 1))
    fi
  done < <(find "$data" -name '*_data.csv' -print0 | sort -z)
else
  echo "fuzz: no real recordings at $data; using the committed and inline seeds only"
fi
GIMBALLAB_FUZZ_WRITE_SEED="$corpus/fuzz_session/seed.gimbal" "$build/tests/fuzz/fuzz_session" \
  >/dev/null 2>&1 || echo "fuzz: could not write the session seed; fuzz_session starts empty"
GIMBALLAB_FUZZ_WRITE_SEED="$corpus/fuzz_broad/seed.hdf5" "$build/tests/fuzz/fuzz_broad" \
  >/dev/null 2>&1 || echo "fuzz: could not write the BROAD seed; fuzz_broad starts from the committed seeds"

failed=()
total_runs=0
for t in "${targets[@]}"; do
  mkdir -p "$build/artifacts/$t"
  log="$build/$t.log"
  # -timeout: one input taking longer than 10 s is a hang; `timeout` bounds the whole run.
  rc=0
  # HDF5 (not instrumented) asks for the sizes a corrupt header claims and handles the refusal
  # (see fuzz_broad.cpp): only memory really used counts there (-rss_limit_mb).
  extra=()
  [ "$t" = fuzz_broad ] && extra=(-malloc_limit_mb=1048576)
  timeout --kill-after=10 $((seconds + 60)) "$build/tests/fuzz/$t" "$corpus/$t" "${extra[@]}" \
    -max_total_time="$seconds" -timeout=10 -max_len=65536 -rss_limit_mb=2048 \
    -artifact_prefix="$build/artifacts/$t/" -print_final_stats=1 >"$log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  runs=${runs:-0}
  total_runs=$((total_runs + runs))
  if [ "$rc" -ne 0 ]; then
    failed+=("$t")
    echo "== $t: FAILED (exit $rc) after $runs runs; log $log, inputs in $build/artifacts/$t/"
    grep -E "ERROR: |SUMMARY: |Test unit written" "$log" | head -5 || true
  else
    echo "== $t: ok, $runs runs in ${seconds} s, corpus $(find "$corpus/$t" -type f | wc -l) files"
  fi
done

end=$(date +%s)
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (${#targets[@]} targets, $total_runs runs, build $((built - start)) s, total $((end - start)) s)"
  exit 1
fi
echo "fuzz: ok (${#targets[@]} targets, $total_runs runs, no crashes; build $((built - start)) s, total $((end - start)) s)"
