#!/usr/bin/env bash
# Runs both suites: native ctest, then the managed NUnit projects under Xvfb. Prints each
# runner's own summary and one closing line with the totals; exits non-zero on any failure.
set -uo pipefail
cd "$(dirname "$0")/.."

status=0
ctest_log=$(mktemp)
(cd build && ctest --output-on-failure -j2) 2>&1 | tee "$ctest_log"
[ "${PIPESTATUS[0]}" -eq 0 ] || status=1

dotnet_log=$(mktemp)
xvfb-run -a -s "-screen 0 1920x1080x24" \
  dotnet test ProbeTool.sln -c Release --no-build --nologo -v q --logger "console;verbosity=minimal" 2>&1 | tee "$dotnet_log"
[ "${PIPESTATUS[0]}" -eq 0 ] || status=1

# ctest: "100% tests passed, 0 tests failed out of 41"
native_total=$(grep -oE 'tests failed out of [0-9]+' "$ctest_log" | grep -oE '[0-9]+$' | tail -1)
native_failed=$(grep -oE '[0-9]+ tests failed out of' "$ctest_log" | grep -oE '^[0-9]+' | tail -1)
native_total=${native_total:-0}; native_failed=${native_failed:-0}
# dotnet test: "Passed!  - Failed:     0, Passed:    26, Skipped:     0, Total:    26"
sum_of() { grep -oE "$1: +[0-9]+" "$dotnet_log" | awk '{s += $2} END {print s + 0}'; }
managed_passed=$(sum_of Passed)
managed_failed=$(sum_of Failed)
managed_skipped=$(sum_of Skipped)
rm -f "$ctest_log" "$dotnet_log"

passed=$((native_total - native_failed + managed_passed))
failed=$((native_failed + managed_failed))
echo "native: $((native_total - native_failed)) passed, $native_failed failed; managed: $managed_passed passed, $managed_failed failed, $managed_skipped skipped"
[ "$passed" -gt 0 ] || status=1
echo "tests: $passed passed, $failed failed, $managed_skipped skipped"
exit $status
