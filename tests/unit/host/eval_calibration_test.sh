#!/bin/sh
# The performer-calibration evaluation harness of issue 12, end to end and
# fast (< 60 s): doppel-fake's routine performer, bodies, placements and
# --then clip; doppel-eval's joint groups and --from-t; and the driver
# doppel-eval-calibration. Checks the harness itself, not the solver's
# accuracy: given the body's true skeleton and the marker offsets the solver
# assumes, the errors are small; given a wrong body, they are large and the
# gate fails; a drawn-placement run prints its tables.
# usage: eval_calibration_test.sh BINDIR   (run from the repository root)
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. tests/unit/host/cli_checks.sh
clip=data/motions/cmu/16_47.bvh

check "doppel-eval-calibration --help" sh -c "'$bin/doppel-eval-calibration' --help | grep -q usage"
# Bad options: one line, exit 2 (usage) or 1 (bad input).
check_error "unknown routine step" 2 "unknown step 'neck'" "$bin/doppel-fake" --performer routine --routine-variant skip=neck
check_error "--then without the routine" 2 "--then: only with --performer routine" "$bin/doppel-fake" --performer idle --then $clip
check_error "--body with a scripted performer" 2 "--body: only with" "$bin/doppel-fake" --performer walk --body synthetic:1
check_error "bad --body" 1 "--body: 'walker'" "$bin/doppel-fake" --performer routine --body walker --out /dev/null
check_error "missing CMU subject" 1 "99_99.bvh" "$bin/doppel-fake" --performer routine --body cmu:99_99 --out /dev/null
check_error "bad --placement" 2 "--placement: 'sideways'" "$bin/doppel-fake" --performer routine --placement sideways
check_error "routine with --seconds" 2 "--seconds: not with --performer routine" "$bin/doppel-fake" --performer routine --seconds 3
check_error "driver: bad mode" 2 "--modes: 'slow'" "$bin/doppel-eval-calibration" --modes slow
check_error "driver: bad body" 1 "synthetic:x" "$bin/doppel-eval-calibration" --bodies synthetic:x
check_error "driver: no solver" 2 "--solver: /nonexistent" "$bin/doppel-eval-calibration" --solver /nonexistent
check_error "driver: bad variant" 2 "--variant: 'lazy'" "$bin/doppel-eval-calibration" --variant lazy

# The routine then a clip: the info names the performed steps and the clip's start.
check "routine + 16_47" "$bin/doppel-fake" --performer routine --body synthetic:1005 --seed 4 --then $clip \
	--placement drawn --out "$tmp/m.jsonl" --truth "$tmp/t.jsonl" --info "$tmp/i.json"
check "info: seven steps" sh -c "test \$(grep -o '\"step\":' '$tmp/i.json' | wc -l) = 7"
check "info: drawn placement" grep -q '"mode":"drawn","seed":4' "$tmp/i.json"
start=$(sed 's/.*"clip":{"start":\([0-9.]*\).*/\1/' "$tmp/i.json")
check "routine + 16_47 solves" "$bin/doppel-solve" --quiet --in "$tmp/m.jsonl" --out "$tmp/s.jsonl"
check "eval --from-t: the clip's 416 frames, joint groups" sh -c "'$bin/doppel-eval' --truth '$tmp/t.jsonl' --solved '$tmp/s.jsonl' --from-t $start >'$tmp/e.txt' &&
	grep -q '^doppel-eval: 416 frames' '$tmp/e.txt' && grep -q '^  knees ' '$tmp/e.txt' && grep -q '^  pooled ' '$tmp/e.txt'"
cat "$tmp/e.txt"
check_error "eval --from-t past the end" 1 "no frames at t >= --from-t 1000" "$bin/doppel-eval" --truth "$tmp/t.jsonl" --solved "$tmp/s.jsonl" --from-t 1000
check "eval warns when few frames are scored" sh -c "'$bin/doppel-eval' --truth '$tmp/t.jsonl' --solved '$tmp/s.jsonl' --from-t $start --min-frames 1000 2>&1 >/dev/null | grep -q 'warning: only 416 frames scored'"
check "quick: one step" sh -c "'$bin/doppel-fake' --performer routine --routine-variant quick --out /dev/null --info '$tmp/q.json' &&
	test \$(grep -o '\"step\":' '$tmp/q.json' | wc -l) = 1"

# The harness against itself, through the driver. The right body (the clip's
# own subject, its skeleton given to the solver) with the markers where the
# solver assumes them: small errors.
check "driver: right body, small errors" "$bin/doppel-eval-calibration" --bodies cmu-clip:16_47 --clips 16_47 \
	--modes quick --placement file --solver-args "--skeleton-bvh $clip" --max-median-cm 1.0 --max-group-median-cm 2.0
cat "$tmp/out"
# A deliberately wrong body (a 1.93 m player solved with the 1.70 m
# subject's skeleton): the limbs' errors are large (the clusters still
# place the trunk), and the gate fails with exit 3.
"$bin/doppel-eval-calibration" --bodies synthetic:1005 --clips 16_47 --modes full --placement file \
	--solver-args "--skeleton-bvh $clip" --max-group-median-cm 4 >"$tmp/wrong.txt" 2>"$tmp/wrong.err"
rc=$?
cat "$tmp/wrong.txt" "$tmp/wrong.err"
if [ $rc = 3 ] && grep -q "over the gate: full routine knees median" "$tmp/wrong.err"; then echo "ok   driver: wrong body fails the gate"
else echo "FAIL driver: wrong body: exit $rc (want 3)"; fail=1; fi
check "driver: wrong body's knees median > 8 cm" awk '/^    knees / { m = $3 } END { exit !(m > 8) }' "$tmp/wrong.txt"
# Drawn placements, both modes, two held-out bodies: the tables and the JSON.
check "driver: drawn placements" "$bin/doppel-eval-calibration" --bodies cmu-clip:09_01,synthetic:1003 --clips 09_01 \
	--jobs 2 --json "$tmp/r.json"
cp "$tmp/out" "$tmp/drawn.txt"
cat "$tmp/drawn.txt"
check "driver: both modes and the group table" sh -c "grep -q '^quick start' '$tmp/drawn.txt' && grep -q '^full routine' '$tmp/drawn.txt' &&
	test \$(grep -c '^    shoulders ' '$tmp/drawn.txt') = 2"
check "driver: JSON" grep -q '"format":"doppel-eval-calibration"' "$tmp/r.json"
# --report-stature: the stature and the missed steps come from the solver's
# calibration report (a wrapper around doppel-solve writes a fixed one).
cat >"$tmp/solver" <<WRAP
#!/bin/sh
report=
args=
while [ \$# -gt 0 ]; do
	if [ "\$1" = --calibration-report ]; then report=\$2; shift 2; continue; fi
	args="\$args \$1"; shift
done
"$bin/doppel-solve" \$args || exit \$?
printf '{"stature":{"value":1.2345},"missed":["arms: not seen","squat"]}\\n' >"\$report"
WRAP
chmod +x "$tmp/solver"
check "driver: --report-stature" "$bin/doppel-eval-calibration" --solver "$tmp/solver" --report-stature \
	--bodies synthetic:1003 --clips 09_01 --modes full --variant skip=arms --json "$tmp/rep.json"
cp "$tmp/out" "$tmp/rep.txt"
cat "$tmp/rep.txt"
check "driver: missed steps compared with the skipped ones" \
	grep -q "name 1 of the 1 steps skipped, and 1 steps performed" "$tmp/rep.txt"
check "driver: stature from the report" grep -q '"stature_solved":1.2345' "$tmp/rep.json"
exit $fail
