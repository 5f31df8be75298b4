#!/bin/sh
# End-to-end checks of the host tools: --help, bad input gives one clear
# line and a non-zero exit, the BVH -> doppel-fake -> doppel-solve ->
# doppel-eval pipeline meets the accuracy bars on a CMU walk (file and
# loopback UDP paths), and the exported BVH parses back.
# usage: cli_test.sh BINDIR   (run from the repository root)
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. tests/unit/host/cli_checks.sh

for t in doppel-fake doppel-solve doppel-eval doppel-body-shape; do
	check "$t --help" sh -c "'$bin/$t' --help | grep -q usage"
done

check_error "unknown option" 2 "--frobnicate: unknown option" "$bin/doppel-fake" --frobnicate
check_error "bad number" 2 "--noise-mm: 'lots'" "$bin/doppel-fake" --noise-mm lots
check_error "unknown performer" 2 "unknown 'moonwalk'" "$bin/doppel-fake" --performer moonwalk
check_error "malformed BVH" 1 "bad_frames.bvh: MOTION" "$bin/doppel-fake" --bvh tests/fixtures/host/bad_frames.bvh
check_error "missing BVH" 1 "cannot open file" "$bin/doppel-fake" --bvh "$tmp/none.bvh"
check_error "malformed JSONL" 1 "bad_markers.jsonl:2: markers" "$bin/doppel-solve" --in tests/fixtures/host/bad_markers.jsonl --out "$tmp/x"
printf '{"format":"doppel-markerset","version":1,"name":"x","marker_diameter_m":0.015,"clusters":[],"markers":[{"label":"a","wire_id":300}]}\n' >"$tmp/ms.json"
check_error "malformed marker set" 1 "markers\[0\].wire_id: value 300 out of range" "$bin/doppel-solve" --markerset "$tmp/ms.json" --in tests/fixtures/host/bad_markers.jsonl
check_error "bad listen address" 1 "--listen" "$bin/doppel-solve" --listen nowhere
check_error "a directory as input" 1 "$tmp: is a directory" "$bin/doppel-solve" --in "$tmp" --out "$tmp/x"
check_error "a directory as BVH" 1 "$tmp: is a directory" "$bin/doppel-fake" --bvh "$tmp"
printf '{"frame":0,"t":0,"markers":[]}\000garbage\n' >"$tmp/nul.jsonl"
check_error "NUL byte in a line" 1 "nul.jsonl:1: JSON: NUL byte at byte 30" "$bin/doppel-solve" --in "$tmp/nul.jsonl" --out "$tmp/x"
printf '[1,2]\n' >"$tmp/array.jsonl"
: >"$tmp/empty.jsonl"
check_error "posture line not an object" 1 "array.jsonl:1: JSON: expected an object" "$bin/doppel-eval" --truth "$tmp/array.jsonl" --solved "$tmp/array.jsonl"
check_error "empty truth" 1 "empty.jsonl: no posture lines" "$bin/doppel-eval" --truth "$tmp/empty.jsonl" --solved "$tmp/array.jsonl"
# doppel-body-shape regenerates the shipped CMU mean body shape exactly.
check "body shape --inc" "$bin/doppel-body-shape" --inc "$tmp/shape.inc"
tail -n +2 host/src/model/cmu_mean_body_shape.inc >"$tmp/shipped.inc"
check "body shape matches the shipped one" sh -c "tail -n +2 '$tmp/shape.inc' | cmp - '$tmp/shipped.inc'"
mkdir "$tmp/noskel"
check_error "body shape, empty folder" 1 "no .bvh files" "$bin/doppel-body-shape" --dir "$tmp/noskel"
check_error "body shape, unwritable --inc" 1 "x.inc: cannot create file: No such file or directory" "$bin/doppel-body-shape" --inc "$tmp/none/x.inc"
check_error "body shape, --inc on a full disk" 1 "/dev/full: write error" "$bin/doppel-body-shape" --inc /dev/full
printf 'HIERARCHY\nROOT Hips\n{\n' >"$tmp/noskel/bad.bvh"
check_error "body shape, malformed skeleton" 1 "bad.bvh" "$bin/doppel-body-shape" --dir "$tmp/noskel"

# Scripted performers run and solve.
for p in idle sway punches walk turn squat step; do
	check "performer $p" sh -c "'$bin/doppel-fake' --performer $p --seconds 3 --height 1.8 | '$bin/doppel-solve' --quiet >/dev/null"
done

# Accuracy through the tools (16_47 walk, markers-only calibration): the
# acceptance bars (median 3 cm, p95 6 cm; noisy median 4 cm) hold, measured
# 0.95/4.60 cm (noisy 1.40/4.91). All nine clips: accuracy_test.cpp.
clip=data/motions/cmu/16_47.bvh
check "fake 16_47" "$bin/doppel-fake" --bvh $clip --out "$tmp/m.jsonl" --truth "$tmp/t.jsonl"
check "solve 16_47" "$bin/doppel-solve" --quiet --in "$tmp/m.jsonl" --out "$tmp/s.jsonl" --bvh-out "$tmp/s.bvh"
check "eval 16_47 median<=3 p95<=6" "$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/s.jsonl" --max-median-cm 3 --max-p95-cm 6
cat "$tmp/out"
# --true-swivel: a second line, with a p95 no larger than the first.
check "eval --true-swivel" "$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/s.jsonl" --true-swivel
cat "$tmp/out"
cp "$tmp/out" "$tmp/swivel.txt"
# (the joint-group table's lines in between are indented.)
check "true swivel p95 <= p95" awk '/^doppel-eval:.*p95/ { v = $0; sub(/.*p95 /, "", v); sub(/ cm.*/, "", v); p[++n] = v + 0 }
	END { exit !(n == 2 && p[2] <= p[1]) }' "$tmp/swivel.txt"
check "exported BVH re-imports" "$bin/doppel-fake" --bvh "$tmp/s.bvh" --jointmap tests/fixtures/host/doppel_jointmap.json --out /dev/null
check "exported BVH has 20 joints" sh -c "test \$(grep -c -E '^[[:space:]]*(ROOT|JOINT) ' '$tmp/s.bvh') = 20"
check "exported BVH at 120 fps" grep -q "Frame Time: 0.00833" "$tmp/s.bvh"
# A 15-minute pause in the take does not stretch the BVH's frame time.
awk 'NR > 300 { match($0, /"t":[0-9.]+/); t = substr($0, RSTART + 4, RLENGTH - 4) + 900
	sub(/"t":[0-9.]+/, sprintf("\"t\":%.6f", t)) } { print }' "$tmp/m.jsonl" >"$tmp/pause.jsonl"
check "solve a take with a pause" "$bin/doppel-solve" --quiet --in "$tmp/pause.jsonl" --out /dev/null --bvh-out "$tmp/pause.bvh"
check "paused take's BVH at 120 fps" grep -q "Frame Time: 0.00833" "$tmp/pause.bvh"
check_error "solve to a full disk" 1 "standard output: write error" sh -c "'$bin/doppel-solve' --quiet --in '$tmp/m.jsonl' >/dev/full"
# --replay sends recorded marker frames as they are: the replayed file
# solves to the same figures as the original.
check "replay 16_47" "$bin/doppel-fake" --replay "$tmp/m.jsonl" --out "$tmp/r.jsonl"
check "solve replayed" "$bin/doppel-solve" --quiet --in "$tmp/r.jsonl" --out "$tmp/sr.jsonl"
"$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/s.jsonl" >"$tmp/e1.txt"
"$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/sr.jsonl" >"$tmp/e2.txt"
check "replayed solves the same" cmp "$tmp/e1.txt" "$tmp/e2.txt"
cat "$tmp/e2.txt"
check_error "replay with noise" 2 "--noise-mm: not with --replay" "$bin/doppel-fake" --replay "$tmp/m.jsonl" --noise-mm 2
check_error "replay and bvh" 2 "give one of --bvh, --performer and --replay" "$bin/doppel-fake" --replay "$tmp/m.jsonl" --bvh $clip
printf '{"frame":0,"t":1,"markers":[]}\n{"frame":1,"t":0.5,"markers":[]}\n' >"$tmp/back.jsonl"
check_error "replay, time backwards" 1 "back.jsonl:2: t: 0.5 s is not after the previous frame's 1 s" "$bin/doppel-fake" --replay "$tmp/back.jsonl" --out "$tmp/x"
check_error "replay, malformed" 1 "bad_markers.jsonl:2: markers" "$bin/doppel-fake" --replay tests/fixtures/host/bad_markers.jsonl
printf '{"frame":0,"t":0,"markers":[]}\n{"frame":1,"t":100000,"markers":[]}\n' >"$tmp/gap.jsonl"
check_error "replay, long gap" 1 "gap.jsonl: frame 1: t jumps" "$bin/doppel-fake" --replay "$tmp/gap.jsonl" --out "$tmp/x"
printf '{"frame":5000000000,"t":0,"markers":[]}\n' >"$tmp/bigframe.jsonl"
check_error "replay, 33-bit frame" 1 "beyond the wire's 32 bits" "$bin/doppel-fake" --replay "$tmp/bigframe.jsonl" --out "$tmp/x"
check_error "replay with --seconds" 2 "--seconds: not with --replay" "$bin/doppel-fake" --replay "$tmp/m.jsonl" --seconds 3
check_error "truth unwritable" 1 "--truth /dev/full: write error" "$bin/doppel-fake" --performer idle --seconds 1 --out /dev/null --truth /dev/full
# Noisy, with dropouts.
check "fake 16_47 noisy" "$bin/doppel-fake" --bvh $clip --noise-mm 2 --dropout 0.05 --out "$tmp/mn.jsonl" --truth "$tmp/tn.jsonl"
check "solve 16_47 noisy" "$bin/doppel-solve" --quiet --in "$tmp/mn.jsonl" --out "$tmp/sn.jsonl"
check "eval 16_47 noisy median<=4" "$bin/doppel-eval" --truth "$tmp/tn.jsonl" --solved "$tmp/sn.jsonl" --max-median-cm 4
cat "$tmp/out"

# Loopback UDP: doppel-fake --udp -> doppel-solve --listen (127.0.0.1 only).
port=$((40000 + $$ % 20000))
"$bin/doppel-solve" --quiet --listen 127.0.0.1:$port --idle-ms 500 --out "$tmp/su.jsonl" &
pid=$!
sleep 0.3
check "fake 16_47 over UDP" "$bin/doppel-fake" --bvh $clip --udp 127.0.0.1:$port --jitter-ms 2 --truth "$tmp/tu.jsonl"
wait $pid || { echo "FAIL doppel-solve --listen"; fail=1; }
# Replay over UDP of frames due together (ten within 0.1 ms, every 0.1 s):
# every frame arrives, in order. Equal times are refused by the reader.
awk '{ sub(/"t":[0-9.]+/, sprintf("\"t\":%.5f", int((NR - 1) / 10) / 10 + ((NR - 1) % 10) * 1e-5)); print }' "$tmp/m.jsonl" >"$tmp/samet.jsonl"
printf '{"frame":0,"t":1,"markers":[]}\n{"frame":1,"t":1,"markers":[]}\n' >"$tmp/equal.jsonl"
check_error "replay, equal times" 1 "equal.jsonl:2: t: 1 s is not after the previous frame's 1 s" "$bin/doppel-fake" --replay "$tmp/equal.jsonl" --out "$tmp/x"
"$bin/doppel-solve" --listen 127.0.0.1:$port --idle-ms 500 --out "$tmp/ss.jsonl" 2>"$tmp/ss.err" &
pid=$!
sleep 0.3
check "replay equal times over UDP" "$bin/doppel-fake" --replay "$tmp/samet.jsonl" --udp 127.0.0.1:$port
wait $pid || { echo "FAIL doppel-solve --listen (replay)"; fail=1; }
n=$(wc -l <"$tmp/m.jsonl")
check "all $n replayed frames in order" grep -q "received $n frames, 0 lost, 0 late" "$tmp/ss.err"
cat "$tmp/ss.err"
# Nobody listening: the send failures are reported and the exit is non-zero.
check_error "udp, nobody listening" 1 "datagrams failed to send" "$bin/doppel-fake" --replay "$tmp/samet.jsonl" --udp 127.0.0.1:$((port + 1))
check "eval UDP median<=3 p95<=6" "$bin/doppel-eval" --truth "$tmp/tu.jsonl" --solved "$tmp/su.jsonl" --max-median-cm 3 --max-p95-cm 6
# Seeded takes for the walking tests (fake/takes.hpp).
check_error "unknown take" 2 "--take: unknown 'jog'" "$bin/doppel-fake" --take jog
check_error "take with --seconds" 2 "--seconds: not with --take" "$bin/doppel-fake" --take walk-1hz --seconds 3
check_error "take with --bvh" 2 "--take: not with" "$bin/doppel-fake" --take walk-1hz --bvh data/motions/cmu/16_47.bvh
check "take walk-dropout" "$bin/doppel-fake" --take walk-dropout --seed 3 --out "$tmp/take.jsonl" --truth "$tmp/taket.jsonl"
check "take: 12 s at 100 fps" test "$(wc -l <"$tmp/take.jsonl")" = 1200
check "take: the 150 ms dropout" test "$(grep -c '"markers":\[\]' "$tmp/take.jsonl")" = 15
check "take solves" "$bin/doppel-solve" --quiet --in "$tmp/take.jsonl" --out /dev/null
cat "$tmp/out"

# Issue 16: a failing run never replaces a good output, and an output never
# overwrites an input (weak class "a failing run destroys a good file", bad case 5).
cp "$tmp/s.jsonl" "$tmp/keep.jsonl"
cp "$tmp/m.jsonl" "$tmp/in-copy.jsonl"
printf 'garbage\n' >"$tmp/garbage.jsonl"
check_error "solve --in X --out X" 1 "the output would overwrite the input" "$bin/doppel-solve" --in "$tmp/in-copy.jsonl" --out "$tmp/in-copy.jsonl"
check "input intact after --in X --out X" cmp "$tmp/m.jsonl" "$tmp/in-copy.jsonl"
check_error "solve --bvh-out X --out X" 1 "--bvh-out and --out name the same file" "$bin/doppel-solve" --in "$tmp/m.jsonl" --out "$tmp/same" --bvh-out "$tmp/same"
check_error "solve garbage onto a good file" 1 "garbage.jsonl:1" "$bin/doppel-solve" --in "$tmp/garbage.jsonl" --out "$tmp/keep.jsonl"
check "good output kept after garbage" cmp "$tmp/s.jsonl" "$tmp/keep.jsonl"
check_error "listen, nothing arrives" 1 "no marker frames received" "$bin/doppel-solve" --quiet --listen 127.0.0.1:$((port + 2)) --idle-ms 10 --out "$tmp/keep.jsonl"
check "good output kept after an empty listen" cmp "$tmp/s.jsonl" "$tmp/keep.jsonl"
check "no temporary left behind" sh -c "! ls '$tmp' | grep -q '\.tmp-'"
check_error "fake --out = --truth" 1 "--out and --truth name the same file" "$bin/doppel-fake" --bvh $clip --out "$tmp/keep.jsonl" --truth "$tmp/keep.jsonl"
check_error "fake --replay X --out X" 1 "the output would overwrite the input --replay" "$bin/doppel-fake" --replay "$tmp/in-copy.jsonl" --out "$tmp/in-copy.jsonl"
check_error "fake --box-id 1.5" 2 "--box-id: '1.5' is not an integer in" "$bin/doppel-fake" --performer idle --box-id 1.5
check_error "fake --seed 0.5" 2 "--seed: '0.5' is not an integer" "$bin/doppel-fake" --performer idle --seed 0.5
check "good output kept after fake refusals" cmp "$tmp/s.jsonl" "$tmp/keep.jsonl"
check_error "eval to a full disk" 1 "standard output: write error" sh -c "'$bin/doppel-eval' --truth '$tmp/t.jsonl' --solved '$tmp/s.jsonl' >/dev/full"
check_error "body shape to a full disk" 1 "standard output: write error" sh -c "'$bin/doppel-body-shape' >/dev/full"
# Renumbered by +415: only one frame number of the two files is shared.
awk '{ match($0, /"frame":[0-9]+/); n = substr($0, RSTART + 8, RLENGTH - 8) + 415; sub(/"frame":[0-9]+/, "\"frame\":" n); print }' "$tmp/s.jsonl" >"$tmp/shifted.jsonl"
"$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/shifted.jsonl" >/dev/null 2>"$tmp/few.err"
check "eval warns when few frames match" grep -q "warning: only 1 of 416 frames match" "$tmp/few.err"
sed -n 3p "$tmp/s.jsonl" | cat "$tmp/s.jsonl" - >"$tmp/repeat.jsonl"
check_error "eval, a repeated posture frame" 1 "repeat.jsonl:417: frame" "$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/repeat.jsonl"
# Issue 12: the calibration routine (arms skipped) -> doppel-solve --calibration-report.
check "routine take, arms skipped" "$bin/doppel-fake" --performer routine --routine-variant skip=arms --body synthetic:21 --placement drawn --seed 21 --noise-mm 1 --fps 100 --out "$tmp/routine.jsonl"
check "solve with a calibration report" "$bin/doppel-solve" --quiet --calib-seconds 60 --in "$tmp/routine.jsonl" --out /dev/null --calibration-report "$tmp/report.json"
check "report format" grep -q '"format": "doppel-calibration-report"' "$tmp/report.json"
check "report: stature measured" sh -c "tr -d ' \n' <'$tmp/report.json' | grep -q '\"stature\":{\"sigma\":[0-9.]*,\"source\":\"measured\"'"
check "report: arms missed" grep -q '"arms: not seen"' "$tmp/report.json"
check "report: head used" sh -c "tr -d ' \n' <'$tmp/report.json' | grep -q '\"name\":\"head\",\"note\":\"\",\"range\":[0-9.]*,\"range_unit\":\"deg\",\"seconds\":[0-9.]*,\"seen\":true,\"used\":true'"
check_error "report in a missing folder" 1 "cannot create file" "$bin/doppel-solve" --quiet --in "$tmp/routine.jsonl" --out /dev/null --calibration-report "$tmp/none/report.json"
check_error "report over the input" 1 "the output would overwrite the input" "$bin/doppel-solve" --quiet --in "$tmp/routine.jsonl" --out /dev/null --calibration-report "$tmp/routine.jsonl"
exit $fail
