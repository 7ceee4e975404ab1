#!/usr/bin/env bash
# `make check-sanitizers` (docs/reliability.md#sanitizers). Three runs, each in its own build
# folder beside ./build so the normal build is untouched:
#  1. ASan + UBSan (Clang, -DPROBETOOL_SANITIZE=address,undefined, with the fuzz targets):
#     the whole ctest suite.
#  2. The managed suite that calls the native code (tests/managed/ProbeTool.Tests) against that
#     instrumented libprobetool.so: PROBETOOL_NATIVE_PATH points the bindings at it and the
#     ASan runtime is LD_PRELOADed into dotnet (it must come first); leak detection is off
#     (the CLR's own allocations are not ours) and SIGSEGV is left to the CLR, which turns
#     null dereferences into exceptions.
#  3. TSan (Clang, -DPROBETOOL_SANITIZE=thread) over the threaded code: ThreadedSource, the
#     live probe's worker and push mode, const calls on one handle from many threads.
# Set SANITIZERS="asan managed tsan" (a subset) to run fewer; exits non-zero on any finding.
# SANITIZE_SCOPE=ci (what .ci/run uses, to stay within CI's hour on 2 cores) cuts to what
# must be covered: under ASan + UBSan the shipped library with pt_abi_tests (every stage
# through the C ABI: bad input, promises, faults, threads, soak), the parsers' own suites
# (pt_core_tests, pt_imageio_tests, pt_camera_tests) and the fuzz targets, instead of every
# stage's suite; TSan over pt_abi_tests only (its Threads.* cover the threaded source, the
# worker, push mode and const calls on one handle).
set -uo pipefail
cd "$(dirname "$0")/.."
ASAN_BUILD=${ASAN_BUILD:-build-asan}
TSAN_BUILD=${TSAN_BUILD:-build-tsan}
SANITIZERS=${SANITIZERS:-asan managed tsan}
JOBS=${JOBS:-2}
SANITIZE_SCOPE=${SANITIZE_SCOPE:-all}
status=0
supp="$PWD/scripts/sanitizers"

# Stops at the first report, with the stack, so ctest marks the test failed.
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:verify_asan_link_order=0:strict_string_checks=1:detect_stack_use_after_return=1:suppressions=$supp/asan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
# OpenCV's gPhoto2 backend, which VideoCapture tries on a file FFmpeg and GStreamer refuse
# (Capture.SpecErrorsAreClear's junk.mp4), leaks libusb's device list in libgphoto2's USB port
# module (22,542 B in 5,007 blocks; cv::VideoCapture(97) alone in a 3-line program leaks the
# same). The module is unloaded before LSan reports, so no suppression can match its frames:
# the backend is switched off here instead (ProbeTool reads cameras through V4L2 only).
export OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"

configure() {  # build-folder, sanitizer list, extra cmake arguments
    local dir=$1 sanitize=$2
    shift 2
    mkdir -p "$dir"
    CC=clang CXX=clang++ cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
        -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" -DPROBETOOL_SANITIZE="$sanitize" -DPROBETOOL_BENCHMARKS=OFF "$@" \
        > "$dir/cmake-configure.log" 2>&1 || { cat "$dir/cmake-configure.log"; return 1; }
}

has() { [[ " $SANITIZERS " == *" $1 "* ]]; }
# Each step's wall time, for the CI budget (docs/reliability.md#ci-time).
started=$SECONDS
step() { echo "== [$((SECONDS - started)) s] $*"; }

if has asan || has managed; then
    step "ASan + UBSan build ($ASAN_BUILD)"
    asan_targets=()
    asan_suites="pt_abi_tests pt_core_tests pt_imageio_tests pt_camera_tests"
    if [ "$SANITIZE_SCOPE" = ci ]; then
        asan_targets=(--target probetool $asan_suites)
        for f in native/fuzz/fuzz_*.cpp; do
            name=$(basename "$f" .cpp)
            [ "$name" = fuzz_image ] && name="fuzz_exr fuzz_png fuzz_jpeg fuzz_tiff fuzz_dng fuzz_hdr"
            asan_targets+=($name)
        done
    fi
    configure "$ASAN_BUILD" address,undefined -DPROBETOOL_FUZZ=ON && cmake --build "$ASAN_BUILD" -j"$JOBS" "${asan_targets[@]}" -- --no-print-directory || status=1
fi
if has asan && [ $status -eq 0 ]; then
    if [ "$SANITIZE_SCOPE" = ci ]; then
        step "ASan + UBSan: $asan_suites"
        for suite in $asan_suites; do
            # The soaks measure resident memory, which ASan's allocator quarantine inflates
            # (measured: 1,467 and 45,587 KiB per 1,000 frames under ASan, flat without it).
            PROBETOOL_SOURCE_DIR="$PWD" "$ASAN_BUILD/native/$suite" --gtest_brief=1 --gtest_filter='-Soak.*' || status=1
        done
    else
        step "ASan + UBSan: ctest"
        # Without the soaks, as in scope ci: they bound resident memory, which ASan inflates.
        (cd "$ASAN_BUILD" && ctest --output-on-failure -j"$JOBS" -E '^Soak\.') || status=1
    fi
fi
if has managed && [ ! -f "$ASAN_BUILD/native/libprobetool.so" ]; then
    echo "sanitizers: the managed run needs $ASAN_BUILD/native/libprobetool.so, which was not built"
    status=1
elif has managed; then
    step "managed suite (tests/managed/ProbeTool.Tests) against the ASan libprobetool.so"
    runtime=$(clang++ -print-file-name=libclang_rt.asan-x86_64.so)
    PROBETOOL_NATIVE_PATH="$PWD/$ASAN_BUILD/native/libprobetool.so" LD_PRELOAD="$runtime" \
        ASAN_OPTIONS="detect_leaks=0:handle_segv=0:allow_user_segv_handler=1:use_sigaltstack=0:abort_on_error=1:suppressions=$supp/asan.supp" \
        xvfb-run -a dotnet test tests/managed/ProbeTool.Tests -c Release --no-build --nologo -v q \
            --filter 'FullyQualifiedName!~ProbeTool.Tests.SoakTests' || status=1  # the soak measures memory, which ASan's quarantine inflates
fi
if has tsan; then
    step "TSan build ($TSAN_BUILD): the threaded suites"
    targets="pt_abi_tests"
    [ "$SANITIZE_SCOPE" = ci ] || targets="$targets pt_capture_tests pt_probe_tests"
    configure "$TSAN_BUILD" thread && cmake --build "$TSAN_BUILD" -j"$JOBS" --target $targets -- --no-print-directory || status=1
    if [ -x "$TSAN_BUILD/native/pt_abi_tests" ]; then
        step "TSan: tests"
        if [ "$SANITIZE_SCOPE" != ci ]; then
            "$TSAN_BUILD/native/pt_capture_tests" --gtest_filter='*Thread*' || status=1
            "$TSAN_BUILD/native/pt_probe_tests" --gtest_filter='*LiveProbe*:*Push*:*Worker*' || status=1
        fi
        "$TSAN_BUILD/native/pt_abi_tests" --gtest_filter='*Thread*:*Live*:*Push*:*Concurrent*:*Snapshot*:-Soak.*' || status=1
    fi
fi
step "done"
[ $status -eq 0 ] && echo "sanitizers: clean" || echo "sanitizers: FINDINGS (see above)"
exit $status
