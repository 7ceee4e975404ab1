#!/usr/bin/env bash
# `make soak` (docs/reliability.md#soak): the long soaks, SOAK_FRAMES frames each (default
# 10000; about 30 minutes each on a loaded 2-core machine, so not in CI, where the suites run
# 400): push mode and the live pipeline on a repeating folder (pt_abi_tests Soak.*), then
# LightProbe push mode (the managed SoakTests). Each writes build/soak/soakN-<run>.csv;
# the chart of all three is build/soak/soak_memory.png. Exits non-zero if any soak fails.
set -uo pipefail
cd "$(dirname "$0")/.."
frames=${SOAK_FRAMES:-10000}
out="$PWD/build/soak"
mkdir -p "$out"
export PROBETOOL_SOAK_FRAMES=$frames PROBETOOL_SOAK_CSV="$out/soak$frames"
status=0
build/native/pt_abi_tests --gtest_filter='Soak.*' || status=1
xvfb-run -a dotnet test tests/managed/ProbeTool.Tests -c Release --no-build --nologo -v q \
    --filter 'FullyQualifiedName~ProbeTool.Tests.SoakTests' --logger 'console;verbosity=detailed' | grep -E 'soak|Passed|Failed' || status=1
./probetool chart soak --csv "$out/soak$frames-push.csv" "$out/soak$frames-folder.csv" "$out/soak$frames-managed.csv" \
    --out "$out/soak_memory.png" || status=1
exit $status
