#!/usr/bin/env bash
# The CLI's cold start: N fresh processes of a command (files in the page cache), the median
# wall time and the median CPU time (user + system, all threads; what the JIT costs, and
# steadier than wall time on a busy machine):  scripts/cold-start.sh N COMMAND [ARGS...]
set -euo pipefail
n=$1; shift
walls=(); cpus=()
for ((i = 0; i < n; i++)); do
  t0=$(date +%s%N)
  cpu=$( { TIMEFORMAT='%U %S'; time "$@" > /dev/null 2>&1; } 2>&1 | tail -1)
  t1=$(date +%s%N)
  walls+=($(( (t1 - t0) / 1000000 )))
  cpus+=($(awk -v u="${cpu% *}" -v s="${cpu#* }" 'BEGIN { printf "%d", (u + s) * 1000 }'))
done
median() { printf '%s\n' "$@" | sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
echo "wall median $(median "${walls[@]}") ms, cpu median $(median "${cpus[@]}") ms, $n runs: $*"
