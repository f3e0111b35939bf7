#!/bin/sh
# A full disk is exit 5 naming the file that could not be written (not 4,
# bad input): sbv validate into a 2 MiB tmpfs, which holds the folder's
# marker but not its images. The control: the same run into a roomy tmpfs
# exits 0. Needs root to mount; exit 77 (skipped) where it cannot.
# usage: full_disk.sh SBV SCENE WORK
set -u
sbv=$1 scene=$2 work=$3
rm -rf "$work" && mkdir -p "$work/small" "$work/roomy" || exit 1
if ! mount -t tmpfs -o size=2m tmpfs "$work/small" 2>/dev/null; then
  echo "skipped: cannot mount a tmpfs here (needs root)"
  exit 77
fi
mount -t tmpfs -o size=256m tmpfs "$work/roomy" || { umount "$work/small"; exit 77; }
trap 'umount "$work/small" "$work/roomy"' EXIT
"$sbv" --quiet validate "$scene" --size 256x256 --methods planar,spherical --metrics pixel --out "$work/small/out" 2> "$work/err.txt"
rc=$?
cat "$work/err.txt"
[ "$rc" -eq 5 ] || { echo "FAIL: full disk gave exit $rc, expected 5"; exit 1; }
grep -q "$work/small/" "$work/err.txt" || { echo "FAIL: the message does not name the file"; exit 1; }
[ ! -e "$work/small/out" ] || { echo "FAIL: a half-written output folder was left"; exit 1; }
"$sbv" --quiet validate "$scene" --size 256x256 --methods planar,spherical --metrics pixel --out "$work/roomy/out" || { echo "FAIL: control run"; exit 1; }
echo "full disk: exit 5 naming the file; the control run passed"
