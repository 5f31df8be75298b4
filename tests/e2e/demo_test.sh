#!/bin/sh
# scripts/demo end to end on the programs already built (no install, no
# build): doppel-capd --camera sim streams to the live solver and all its
# marker frames reach it, the
# CMU walk streams with the 1 % loss asked for, the walk scores within the
# accuracy bars, and the outputs are written.
# usage: demo_test.sh BUILD_DIR   (run from the repository root)
set -u
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
if ! DOPPEL_BUILD_DIR=$1 DOPPEL_DEMO_SKIP_BUILD=1 bash scripts/demo --seconds 3 --out "$tmp/out" >"$tmp/log" 2>&1; then
	echo "FAIL scripts/demo exited non-zero"; cat "$tmp/log"; exit 1
fi
cat "$tmp/log"
want() { # legend, extended regex the log must match
	if grep -Eq -- "$2" "$tmp/log"; then echo "ok   $1"; else echo "FAIL $1: no line matches '$2'"; fail=1; fi
}
want "box streams, reconstructs and labels" "box: 900 camera images -> 300 marker frames \([0-9]+ partial\), [0-9]+ markers reconstructed, [0-9]+ labelled"
want "box latency reported" "box: frames available -> datagram sent over 300 frames: p50 [0-9]+ us, p99 [0-9]+ us"
if [ -s "$tmp/out/booth/calibration.json" ]; then echo "ok   rig calibration written for the host"; else echo "FAIL no booth/calibration.json"; fail=1; fi
# The two streams' receiver lines, in order: the booth's (all 300 frames,
# 1 % slack for a starved CI machine) and the walk's (1 % loss asked for).
grep 'received [0-9]* frames' "$tmp/log" >"$tmp/received"
if [ "$(wc -l <"$tmp/received")" = 2 ]; then echo "ok   two streams received"; else echo "FAIL want two receiver lines"; fail=1; fi
if sed -n 1p "$tmp/received" | grep -Eq "0 duplicates, 0 bad, 0 rejected" &&
	sed -n 1p "$tmp/received" | awk '{ n = $0; sub(/.*received /, "", n); sub(/ frames.*/, "", n); exit !(n + 0 >= 297) }'; then
	echo "ok   booth stream complete"; else echo "FAIL booth stream incomplete or with bad datagrams"; fail=1; fi
if sed -n 2p "$tmp/received" | grep -Eq "received 4[0-9][0-9] frames, [0-9]+ lost, [0-9]+ late, 0 duplicates, 0 bad, 0 rejected"; then
	echo "ok   walk stream received"; else echo "FAIL walk stream"; fail=1; fi
if [ "$(grep -c 'host: calibration: .* stature' "$tmp/log")" = 2 ]; then echo "ok   calibrated twice"; else echo "FAIL want two calibrations"; fail=1; fi
# The walk's accuracy: median <= 3 cm, p95 <= 6 cm (noisy, lossy stream).
if awk '/accuracy against the clip/ { m = $0; sub(/.*median /, "", m); sub(/ cm.*/, "", m)
	p = $0; sub(/.*p95 /, "", p); sub(/ cm.*/, "", p); found = 1; ok = (m + 0 <= 3 && p + 0 <= 6) }
	END { exit !(found && ok) }' "$tmp/log"; then echo "ok   walk accuracy"; else echo "FAIL walk accuracy"; fail=1; fi
for f in booth.bvh booth.posture.jsonl cmu_16_47.bvh cmu_16_47.posture.jsonl; do
	if [ -s "$tmp/out/$f" ]; then echo "ok   wrote $f"; else echo "FAIL $f missing or empty"; fail=1; fi
done
exit $fail
