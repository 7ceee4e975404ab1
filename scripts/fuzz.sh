#!/usr/bin/env bash
# `make fuzz` (docs/reliability.md#fuzzing): runs every libFuzzer target of the ASan build
# (build-asan/fuzz, made by scripts/check-sanitizers.sh or `make check-sanitizers`) for
# FUZZ_SECONDS each (default 10: the CI's short run), starting from the seed corpus in
# native/fuzz/corpus/<target> plus what earlier runs found (build-asan/fuzz/corpus/<target>),
# and the regression inputs in native/fuzz/regressions/<target> (every crash found, fixed).
# A crash, a leak, a timeout (> FUZZ_TIMEOUT s on one input) or more than 2 GiB for one input fails the
# run; the input is saved under build-asan/fuzz/findings/<target>/.
# FUZZ_TARGETS="fuzz_png fuzz_exr" runs a subset. FUZZ_TIMEOUT (default 10 s) is libFuzzer's
# per-input limit, which is wall time: a run at nice 19 on a machine loaded beyond its cores
# raises it so that waiting for CPU is not reported as a slow input (docs/reliability.md).
set -uo pipefail
cd "$(dirname "$0")/.."
ASAN_BUILD=${ASAN_BUILD:-build-asan}
FUZZ_SECONDS=${FUZZ_SECONDS:-10}
FUZZ_TIMEOUT=${FUZZ_TIMEOUT:-10}
bin="$ASAN_BUILD/fuzz"
[ -d "$bin" ] || { echo "fuzz: $bin is missing: run make check-sanitizers (or scripts/check-sanitizers.sh) first" >&2; exit 1; }
targets=${FUZZ_TARGETS:-$(cd "$bin" && ls fuzz_* 2>/dev/null)}
# libFuzzer links libstdc++ ahead of the shared ASan runtime; neither defines malloc, so the
# runtime still interposes it and the order check is switched off.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:verify_asan_link_order=0:suppressions=$PWD/scripts/sanitizers/asan.supp"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$PWD/scripts/sanitizers/ubsan.supp"
status=0
for t in $targets; do
    corpus="$bin/corpus/$t" findings="$bin/findings/$t"
    mkdir -p "$corpus" "$findings"
    seeds=native/fuzz/corpus/$t regressions=native/fuzz/regressions/$t
    dirs=("$corpus")
    [ -d "$seeds" ] && dirs+=("$seeds")
    # The regression inputs first, one by one: each was a crash once.
    if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
        "$bin/$t" -runs=1 "$regressions"/* > "$findings/regressions.log" 2>&1 || { echo "fuzz: $t: a regression input fails again"; tail -30 "$findings/regressions.log"; status=1; }
    fi
    log="$findings/run.log"
    TMPDIR=$(mktemp -d) "$bin/$t" -max_total_time="$FUZZ_SECONDS" -timeout="$FUZZ_TIMEOUT" -rss_limit_mb=2048 -max_len=65536 \
        -artifact_prefix="$findings/" -print_final_stats=1 "${dirs[@]}" > "$log" 2>&1
    rc=$?
    execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$')
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1)
    if [ $rc -ne 0 ]; then
        echo "fuzz: $t: FINDING (exit $rc) after ${execs:-?} executions; input in $findings/"
        grep -E 'ERROR|SUMMARY|terminate|what\(\)' "$log" | head -5
        status=1
    else
        echo "fuzz: $t: ${execs:-?} executions in ${FUZZ_SECONDS} s, ${cov:-cov ?}, no finding"
    fi
done
exit $status
