#!/bin/sh
# The exported avatar motion opens in Blender: a CMU clip goes through
# doppel-fake and doppel-solve --bvh-out, Blender's own BVH importer loads the
# result (headless), and every sampled bone head must land within 1 mm of the
# segment origin doppel-solve wrote, every bone within 1 mrad of its rotation. Skips (77) when Blender is not installed
# (scripts/deps.txt installs it).
# usage: blender_import.sh BIN_DIR   (run from the repository root)
set -eu
bin=$1
if ! command -v blender >/dev/null 2>&1; then
	echo "blender_import: SKIP: blender is not installed (apt-get install blender)"
	exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin/doppel-fake" --bvh data/motions/cmu/16_47.bvh --out "$tmp/m.jsonl"
"$bin/doppel-solve" --in "$tmp/m.jsonl" --out "$tmp/s.jsonl" --bvh-out "$tmp/s.bvh" --quiet
out=$(blender --background --factory-startup --python tests/e2e/blender_bvh_check.py -- \
	"$tmp/s.bvh" "$tmp/s.jsonl" 2>&1 || true)
line=$(printf '%s\n' "$out" | grep '^blender-check:' || true)
if [ -z "$line" ]; then
	printf '%s\n' "$out" | tail -20
	echo "blender_import: FAIL: Blender printed no result"
	exit 1
fi
echo "$line"
case "$line" in
"blender-check: ok:"*) exit 0 ;;
*) exit 1 ;;
esac
