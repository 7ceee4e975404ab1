#!/usr/bin/env bash
# Draws the native link graph (stage libraries and the plugin, no external libraries) as a PNG:
#   scripts/dependency-graph.sh [SOURCE_DIR] [OUT.png]
# The simulation (pt_studio) is drawn red: no production stage may sit above it.
# docs/images/dependencies-after.png is this script on the tree; -before.png on commit 08dbe9f
# (git archive 08dbe9f | tar -x -C DIR, then this script on DIR).
set -euo pipefail
src=$(cd "${1:-$(dirname "$0")/..}" && pwd)
out=${2:-docs/images/dependencies-after.png}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/CMakeGraphVizOptions.cmake" <<'OPTIONS'
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
set(GRAPHVIZ_IGNORE_TARGETS "probetool_opencv;probetool_mrcal;ProbeTool::probetool")
OPTIONS
cmake -S "$src" -B "$tmp" -DPROBETOOL_TESTS=OFF -DPROBETOOL_BENCHMARKS=OFF --graphviz="$tmp/graph.dot" > "$tmp/configure.log" \
  || { cat "$tmp/configure.log"; exit 1; }
# The plugin on top, what it uses below; no legend; the studio red.
perl -0pe 's/subgraph clusterLegend \{.*?\n\}\n//s; s/(label = "pt_studio"[^\]]*)/$1, color = "red", fontcolor = "red"/' \
  "$tmp/graph.dot" > "$tmp/styled.dot"
mkdir -p "$(dirname "$out")"
dot -Tpng "$tmp/styled.dot" -o "$out"
echo "wrote $out"
