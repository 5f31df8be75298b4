#!/bin/sh
# scripts/demo end to end on the programs already built (no install, no
# build), headless: doppel-capd --camera sim --script demo streams to
# doppel-host over loopback UDP; at least 99 % of its marker frames arrive,
# the host calibrates, sees at least one walk and one reaction, and writes
# screenshots that are not blank, a frame strip, a video, the avatar's log
# and BVH; the CMU walk streams with the 1 % loss asked for and scores
# within the accuracy bars; the summary states all of it.
# usage: demo_test.sh BUILD_DIR   (run from the repository root)
set -u
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
if ! DOPPEL_BUILD_DIR=$1 DOPPEL_DEMO_SKIP_BUILD=1 bash scripts/demo --headless --out "$tmp/out" >"$tmp/log" 2>&1; then
	echo "FAIL scripts/demo exited non-zero"; cat "$tmp/log"; exit 1
fi
cat "$tmp/log"
want() { # legend, extended regex the log must match
	if grep -Eq -- "$2" "$tmp/log"; then echo "ok   $1"; else echo "FAIL $1: no line matches '$2'"; fail=1; fi
}
want "box streams, reconstructs and labels" "box: 3900 camera images -> 1300 marker frames \([0-9]+ partial\), [0-9]+ markers reconstructed, [0-9]+ labelled"
want "box latency reported" "box: frames available -> datagram sent over 1300 frames: p50 [0-9]+ us, p99 [0-9]+ us"
want "host calibrated the performer" "host: calibration: [0-9]+ frames, stature"
want "summary: latency" "latency box -> host: p50 [0-9.]+ ms, p99 [0-9.]+ ms"
want "summary: at least one walk" "walking: [1-9][0-9]* started \([0-9.]+ s"
want "summary: at least one reaction" "reactions: [1-9][0-9]* \([0-9.]+ s type [abc]"
want "summary: hits" "hits: [1-9][0-9]* \(.*chest 45.0 N s \(scripted\)"
# >= 99 % of the box's frames received (1 % slack for a starved CI machine).
if awk '/frames: [0-9]+ sent by the box/ { s = $2; r = $7; found = 1 } END { exit !(found && s == 1300 && r >= 0.99 * s) }' "$tmp/log"; then
	echo "ok   summary: >= 99 % of the frames received"; else echo "FAIL summary: frames received"; fail=1; fi
want "walk stream received" "solver: received 4[0-9][0-9] frames, [0-9]+ lost, [0-9]+ late, 0 duplicates, 0 bad, 0 rejected"
# The walk's accuracy: median <= 3 cm, p95 <= 6 cm (noisy, lossy stream).
if awk '/accuracy against the clip/ { m = $0; sub(/.*median /, "", m); sub(/ cm.*/, "", m)
	p = $0; sub(/.*p95 /, "", p); sub(/ cm.*/, "", p); found = 1; ok = (m + 0 <= 3 && p + 0 <= 6) }
	END { exit !(found && ok) }' "$tmp/log"; then echo "ok   walk accuracy"; else echo "FAIL walk accuracy"; fail=1; fi
for f in calibration.json avatar.jsonl avatar.bvh host.mp4 cmu_16_47.bvh cmu_16_47.posture.jsonl; do
	if [ -s "$tmp/out/$f" ]; then echo "ok   wrote $f"; else echo "FAIL $f missing or empty"; fail=1; fi
done
# The pictures: present, and not blank (a wide spread of luma: sky, floor,
# characters and HUD; a blank or single-colour picture has none).
shots=$(ls "$tmp/out"/host*.png "$tmp/out/strip.png" 2>/dev/null | wc -l)
if [ "$shots" -ge 3 ]; then echo "ok   $shots pictures written"; else echo "FAIL only $shots pictures"; fail=1; fi
for png in "$tmp/out"/host*.png "$tmp/out/strip.png"; do
	[ -e "$png" ] || continue
	range=$(ffmpeg -v error -i "$png" -vf signalstats,metadata=print:file=- -f null - 2>/dev/null |
		awk -F= '/YMIN/ { lo = $2 } /YMAX/ { hi = $2 } END { print hi - lo }')
	if [ "${range:-0}" -ge 100 ]; then echo "ok   $(basename "$png") is not blank (luma range $range)"
	else echo "FAIL $(basename "$png") looks blank (luma range ${range:-?})"; fail=1; fi
done
exit $fail
