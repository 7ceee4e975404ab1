# ProbeTool: `make demo` and `make test` do all the set-up on a fresh Debian 12 machine
# with the .NET SDK (apt packages, NuGet restore, CMake, Xvfb).
BUILD      ?= build
CONFIG     ?= Release
DEMO_OUT   ?= out/demo
STAMP      := $(BUILD)/.deps-installed

.PHONY: all deps native managed mirrors test demo bench bench-quick bench-programs clean check-sanitizers fuzz check-full-disk soak check-blender

all: native managed

# Installs missing Debian packages; the stamp makes a warm run skip even the check.
$(STAMP): scripts/install-deps.sh
	@scripts/install-deps.sh
	@mkdir -p $(BUILD) && touch $@

deps: $(STAMP)

native: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=$(CONFIG) > $(BUILD)/cmake-configure.log || { cat $(BUILD)/cmake-configure.log; exit 1; }
	@cmake --build $(BUILD) -j2 -- --no-print-directory

managed: deps native
	@dotnet build ProbeTool.sln -c $(CONFIG) --nologo -v q -clp:ErrorsOnly

test: native managed
	@scripts/test.sh

# The C# struct mirrors from probetool.h (after any struct change; ctest interop.mirrors_current).
mirrors:
	@python3 scripts/interop_mirrors.py native/include/probetool/probetool.h managed/ProbeTool/Interop/Structs.g.cs

# ASan+UBSan ctest, the managed suite on the ASan library, TSan on the threaded suites, in
# build-asan/ and build-tsan/ (docs/reliability.md).
check-sanitizers: deps managed
	@scripts/check-sanitizers.sh

# The full-disk test on a real 1 MiB tmpfs, native and managed writers (needs root or user
# namespaces to mount; says so and passes where it cannot).
check-full-disk: native managed
	@scripts/check-full-disk.sh

# Blender Cycles frames of a chrome ball on a post beside the tag (an independent renderer),
# the tag pose and `calibrate sphere` checked against the scene (tests/renderers/blender; not in
# `make test`; installs blender when missing).
check-blender: native managed
	@tests/renderers/blender/check.sh

# The long soaks (SOAK_FRAMES, default 10000, frames each; not in CI) and their chart.
soak: native managed
	@scripts/soak.sh

# Each libFuzzer target for FUZZ_SECONDS (default 10) from its seed corpus (after check-sanitizers).
fuzz: deps
	@scripts/fuzz.sh

# Without a display the demo's hidden GL window runs on Xvfb.
demo: native managed
	@if [ -n "$$DISPLAY" ]; then ./probetool demo --out $(DEMO_OUT); \
	 else xvfb-run -a -s "-screen 0 1920x1080x24" ./probetool demo --out $(DEMO_OUT); fi

clean:
	rm -rf $(BUILD) out
	dotnet clean ProbeTool.sln -v q --nologo > /dev/null 2>&1 || true

# The one bench: every stage's speed against accuracy with its baselines, the stability map
# and the model choices (bench.json, charts, summary.md; docs/formats.md#benchjson).
# The shadows stage renders (hidden GL window): on Xvfb without a display.
bench: native managed
	@if [ -n "$$DISPLAY" ]; then ./probetool bench --out $(BUILD)/bench; \
	 else xvfb-run -a -s "-screen 0 1920x1080x24" ./probetool bench --out $(BUILD)/bench; fi

bench-quick: native managed
	@if [ -n "$$DISPLAY" ]; then ./probetool bench --quick --out $(BUILD)/bench-quick; \
	 else xvfb-run -a -s "-screen 0 1920x1080x24" ./probetool bench --quick --out $(BUILD)/bench-quick; fi

# The separate Google Benchmark programs (per-stage detail the one bench does not repeat).
bench-programs: native managed
	@$(BUILD)/native/pt_bench --benchmark_time_unit=ms
	@$(BUILD)/native/pt_probe_bench --benchmark_counters_tabular=true
	@$(BUILD)/native/pt_lighting_bench
	@$(BUILD)/native/pt_hdr_bench --benchmark_time_unit=ms
	@$(BUILD)/native/pt_marker_bench --benchmark_counters_tabular=true
	@mkdir -p $(BUILD)/bench
	@$(BUILD)/native/pt_calibration_bench --csv $(BUILD)/bench/calibration.csv
	@./probetool chart calibration --csv $(BUILD)/bench/calibration.csv --out $(BUILD)/bench
