#!/usr/bin/env bash
# `make check-full-disk` (docs/reliability.md#bad-input): a full disk on a real small tmpfs.
#  1. BadInput.FullDiskKeepsThePreviousOutputs of pt_abi_tests with PROBETOOL_FULL_DISK_DIR
#     on a 1 MiB tmpfs (the test fills it: the native writers meet ENOSPC); in ctest the same
#     test runs with a file-size limit instead, which needs no privileges.
#  2. A managed writer (`probetool chart soak`, through AtomicFile) on the full tmpfs: exit
#     code 2, an error naming the file, the previous chart byte for byte, no temporary left.
# Mounting needs root (or an unprivileged user namespace, `unshare -rm`); where neither is
# allowed it says so and exits 0 (the RLIMIT_FSIZE variant still ran in ctest).
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
if [ -z "${PROBETOOL_FULL_DISK_INSIDE:-}" ]; then
    mnt=$(mktemp -d)
    trap 'rmdir "$mnt" 2>/dev/null' EXIT
    if [ "$(id -u)" -eq 0 ] && mount -t tmpfs -o size=1m probetool-full-disk "$mnt" 2>/dev/null; then
        PROBETOOL_FULL_DISK_INSIDE="$mnt" "$0"
        status=$?
        umount "$mnt"
        exit $status
    fi
    if unshare -rm true 2>/dev/null; then
        exec unshare -rm sh -c "mount -t tmpfs -o size=1m probetool-full-disk '$mnt' && PROBETOOL_FULL_DISK_INSIDE='$mnt' '$0'"
    fi
    echo "check-full-disk: not run: mounting a tmpfs needs root or user namespaces here (ctest ran the RLIMIT_FSIZE variant)"
    exit 0
fi

mnt=$PROBETOOL_FULL_DISK_INSIDE
# The built CLI itself: ./probetool would rebuild first when a source is newer than the build.
PROBETOOL_CLI=(dotnet managed/ProbeTool.Cli/bin/Release/net10.0/probetool.dll)
status=0
echo "== the native writers on a full 1 MiB tmpfs ($mnt)"
mkdir -p "$mnt/native"
PROBETOOL_FULL_DISK_DIR="$mnt/native" "$BUILD/native/pt_abi_tests" --gtest_filter='BadInput.FullDisk*' || status=1
rm -rf "$mnt/native"

echo "== a managed writer (probetool chart soak) on the full tmpfs"
out="$mnt/managed"
mkdir -p "$out"
"${PROBETOOL_CLI[@]}" chart soak --csv docs/figures/soak_2000.csv --out "$out/soak.png" > /dev/null || { echo "check-full-disk: the first chart failed"; status=1; }
cp "$out/soak.png" "$BUILD/full-disk-before.png"
dd if=/dev/zero of="$out/filler" bs=4k 2>/dev/null  # until the disk says no
"${PROBETOOL_CLI[@]}" chart soak --csv docs/figures/soak_2000.csv --out "$out/soak.png" > "$BUILD/full-disk.log" 2>&1
rc=$?
if [ $rc -ne 2 ]; then echo "check-full-disk: probetool chart soak on a full disk: exit $rc, expected 2"; status=1; fi
grep -q "soak.png" "$BUILD/full-disk.log" || { echo "check-full-disk: the error does not name soak.png:"; cat "$BUILD/full-disk.log"; status=1; }
grep -q "\.tmp-" "$BUILD/full-disk.log" && { echo "check-full-disk: the error names the temporary:"; cat "$BUILD/full-disk.log"; status=1; }
cmp -s "$out/soak.png" "$BUILD/full-disk-before.png" || { echo "check-full-disk: the previous soak.png changed"; status=1; }
ls -A "$out" | grep -q "\.tmp-" && { echo "check-full-disk: a temporary was left behind: $(ls -A "$out")"; status=1; }
echo "probetool chart soak on the full disk: exit $rc, $(head -1 "$BUILD/full-disk.log")"
[ $status -eq 0 ] && echo "check-full-disk: clean" || echo "check-full-disk: FAILED"
exit $status
