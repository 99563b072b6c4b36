#!/usr/bin/env bash
# Fuzzes the TIFF reader core (voxx-fuzz-tiff, ASan + UBSan + libFuzzer) for SECONDS on JOBS
# independent processes (different seeds, one corpus folder each, started from the generated
# seeds and the kept regressions), then prints the total number of executions and every finding.
#   scripts/fuzz.sh [SECONDS=600] [JOBS=nproc]
# Builds build-asan/ first (scripts/sanitize.sh) unless VOXX_FUZZ_BIN names a binary. Findings
# (crash-*, leak-*, timeout-*, oom-* inputs) land in $VOXX_FUZZ_WORK/artifacts (default
# build-asan/fuzz-run); keep each in Testing/Data/Fuzz/tiff/ once fixed. Exit status 1 when
# anything was found.
#   VOXX_FUZZ_LAUNCH  a prefix for the binary, e.g. "ld-linux-x86-64.so.2 --library-path DIR"
#   VOXX_FUZZ_SEEDS   a seed folder instead of running voxx-fuzz-seeds
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-600}"
jobs="${2:-$(nproc)}"
bin="${VOXX_FUZZ_BIN:-}"
if [ -z "$bin" ]; then
  "$root/scripts/sanitize.sh" >/dev/null
  bin="$root/build-asan/voxx-fuzz-tiff"
fi
work="${VOXX_FUZZ_WORK:-$root/build-asan/fuzz-run}"
corpus="${VOXX_FUZZ_CORPUS:-$work/corpus}"
seeds="${VOXX_FUZZ_SEEDS:-$work/seeds}"
mkdir -p "$work/artifacts" "$work/logs" "$corpus"
if [ -z "${VOXX_FUZZ_SEEDS:-}" ]; then
  "$root/build-asan/voxx-fuzz-seeds" "$seeds" >/dev/null
fi
launch=(${VOXX_FUZZ_LAUNCH:-})
echo "voxx fuzz: $jobs job(s) for $seconds s"
for i in $(seq 1 "$jobs"); do
  mkdir -p "$corpus/$i"
  # -malloc_limit_mb catches any single allocation over 512 MiB (an unbounded allocation);
  # -rss_limit_mb bounds the process, whose resident size also grows with the corpus and with
  # ASan's quarantine over a long run (kept small here).
  ASAN_OPTIONS="${ASAN_OPTIONS:-quarantine_size_mb=64}" \
  "${launch[@]}" "$bin" -max_total_time="$seconds" -seed="$i" -rss_limit_mb=2048 \
    -malloc_limit_mb=512 -timeout=10 -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
    "$corpus/$i" "$seeds" "$root/Testing/Data/Fuzz/tiff" >"$work/logs/job$i.log" 2>&1 &
done
wait || true
total=0
for f in "$work"/logs/job*.log; do
  n=$(awk '/stat::number_of_executed_units/{print $2}' "$f" | tail -1)
  if [ -z "$n" ]; then
    echo "voxx fuzz: $(basename "$f") ended without final statistics:"; tail -30 "$f"
  fi
  total=$((total + ${n:-0}))
done
findings=$(ls "$work/artifacts" | wc -l)
echo "voxx fuzz: $total executions in total on $jobs job(s), $findings finding(s)"
ls -l "$work/artifacts"
[ "$findings" -eq 0 ]
