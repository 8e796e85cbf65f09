#!/usr/bin/env bash
# Runs every fuzz target of BUILD (default build-fuzz) for SECONDS (default 60) each, one at a
# time (in-process, one job), starting from its seed corpus tests/fuzz/corpus/<target>. New
# interesting inputs go to BUILD/corpus/<target> (the repository's seeds stay as they are); a
# crash is written to BUILD/findings/<target>/ and makes the script fail.
# Usage: tests/fuzz/run_fuzzers.sh [BUILD] [SECONDS] [TARGET...]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-build-fuzz}"
seconds="${2:-60}"
shift $(( $# > 2 ? 2 : $# ))
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(openpose pcd rig scenario joint_states expression_model propagate_model)
fi
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
status=0
for t in "${targets[@]}"; do
  exe="$build/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz: $exe not built" >&2; exit 1; }
  work="$build/corpus/$t"
  findings="$build/findings/$t"
  mkdir -p "$work" "$findings"
  echo "fuzz: $t for ${seconds} s"
  # -close_fd_mask=1: the propagate target prints its results; -rss_limit_mb: PCL may allocate
  # what a header claims before it fails, which is not a finding up to this limit.
  if ! nice -n 10 "$exe" -max_total_time="$seconds" -close_fd_mask=1 \
      -rss_limit_mb=4096 -timeout=25 -print_final_stats=1 -artifact_prefix="$findings/" \
      "$work" "$root/tests/fuzz/corpus/$t" > "$build/fuzz_$t.log" 2>&1; then
    echo "fuzz: $t FOUND A PROBLEM (see $build/fuzz_$t.log, inputs in $findings)" >&2
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^Done" "$build/fuzz_$t.log" | tr '\n' ' '; echo
done
exit $status
