#!/bin/sh
# End-to-end checks of doppel-host: --help, bad input gives one clear line
# and a non-zero exit, headless runs through marker synthesis, calibration
# and the solver give the reactions the issue asks for (a small hit type
# (a), a large one type (c), the stand-up, then tracking), the same input and
# seed give the same log (sha256), and build-db writes an index the host
# reads.
# usage: host_cli_test.sh BINDIR   (run from the repository root)
set -u
bin=$1
host=$bin/doppel-host
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. tests/unit/host/cli_checks.sh
run() { # log, extra options...: a headless run on the idle performer
	log=$1; shift
	"$host" --headless --input fake:idle --seconds 14 --no-opponent --no-walk --quiet --log-json "$log" "$@"
}

check "doppel-host --help" sh -c "'$host' --help | grep -q usage"
check "doppel-host build-db --help" sh -c "'$host' build-db --help | grep -q build-db"
check_error "no --headless and no display" 2 "run with --headless" env -u DISPLAY -u WAYLAND_DISPLAY "$host" --input fake:idle --log-json "$tmp/x.jsonl"
check_error "no --log-json" 2 "--log-json is required" "$host" --headless --input fake:idle
check_error "no --input" 2 "--input is required" "$host" --headless --log-json "$tmp/x.jsonl"
check_error "bad --size" 2 "--size: '12x9000'" "$host" --headless --input fake:idle --screenshot "$tmp/x.png" --size 12x9000
check_error "odd size for --video" 2 "even" "$host" --headless --input fake:idle --video "$tmp/x.mp4" --size 641x360
check_error "--screenshot-every alone" 2 "--screenshot-every needs" "$host" --headless --input fake:idle --log-json "$tmp/x.jsonl" --screenshot-every 5
check_error "bad overlay" 2 "--overlays: 'xcom'" "$host" --headless --input fake:idle --screenshot "$tmp/x.png" --overlays balance,xcom
check_error "two outputs, one file" 2 "named by two outputs" "$host" --headless --input fake:idle --log-json "$tmp/x.jsonl" --record-bvh "$tmp/x.jsonl"
check_error "bad udp address" 1 "expected udp://A.B.C.D:PORT" "$host" --headless --input udp://localhost --log-json "$tmp/x.jsonl"
check_error "bad --allow" 1 "--allow: 'nowhere'" "$host" --headless --input udp://127.0.0.1:45999 --allow nowhere --log-json "$tmp/x.jsonl"
check_error "unknown option" 2 "--bogus: unknown option" "$host" --headless --bogus
check_error "bad seed" 2 "--seed" "$host" --headless --input fake:idle --log-json "$tmp/x.jsonl" --seed x
check_error "bad rate" 2 "--rate" "$host" --headless --input fake:idle --log-json "$tmp/x.jsonl" --rate 50
check_error "unknown scenario" 1 "'dance' is not a scenario" "$host" --headless --quiet --input fake:dance --log-json "$tmp/x.jsonl"
check_error "missing input" 1 "$tmp/none.jsonl: cannot open" "$host" --headless --quiet --input "$tmp/none.jsonl" --log-json "$tmp/x.jsonl"
printf '{"t":1,"segment":"chst","direction":[0,0,-1],"impulse":20}\n' >"$tmp/badhits.jsonl"
check_error "bad hit segment" 1 "badhits.jsonl:1: segment: 'chst'" run "$tmp/x.jsonl" --hits "$tmp/badhits.jsonl"
printf '{"t":1,"segment":"chest","direction":[0,0,-1]}\n' >"$tmp/badhits2.jsonl"
check_error "hit without impulse" 1 "badhits2.jsonl:1: impulse: missing" run "$tmp/x.jsonl" --hits "$tmp/badhits2.jsonl"
check_error "log in a missing folder" 1 "cannot create file" run "$tmp/no/such/dir/log.jsonl"
[ ! -e "$tmp/x.jsonl" ] && echo "ok   failed runs leave no log" || { echo "FAIL a failed run wrote a log"; fail=1; }

# build-db: two generated clips, a broken sidecar, a clip that is not BVH.
src=data/motions/reactions
cp "$src/chest_a000_l.bvh" "$src/chest_a000_l.json" "$src/chest_a180_s.bvh" "$src/chest_a180_s.json" "$tmp/"
check "build-db on two clips" "$host" build-db "$tmp/chest_a000_l.bvh" "$tmp/chest_a180_s.bvh" --out "$tmp/index.json"
check "index names both clips" sh -c "grep -q chest_a000_l.bvh '$tmp/index.json' && grep -q '\"outcome\": \"recover\"' '$tmp/index.json'"
cp "$src/chest_a090_m.bvh" "$tmp/broken.bvh"
sed 's/"outcome": *"[a-z]*"/"outcome": "tumble"/' "$src/chest_a090_m.json" >"$tmp/broken.json"
check_error "build-db: bad outcome" 1 "broken.json: outcome: 'tumble'" "$host" build-db "$tmp/broken.bvh" --out "$tmp/i2.json"
printf 'not a bvh\n' >"$tmp/junk.bvh"
check_error "build-db: not a BVH" 1 "junk.bvh" "$host" build-db "$tmp/junk.bvh" --out "$tmp/i3.json"
check_error "build-db: no clips" 2 "no clips" "$host" build-db

# Reactions through the whole pipeline (markers -> calibration -> solver ->
# controller), chest hits at 3 s from the front and from the left: small ones
# on the whole database, large ones on an index of the generated falls (which
# of the whole database's keys is nearest is the search's business: README).
check "build-db on the 24 large clips" "$host" build-db "$src"/*_l.bvh --out "$tmp/falls.json"
for dir in "0,0,-1" "1,0,0"; do
	printf '{"t":3.0,"segment":"chest","direction":[%s],"impulse":15}\n' "$dir" >"$tmp/small.jsonl"
	printf '{"t":3.0,"segment":"chest","direction":[%s],"impulse":110}\n' "$dir" >"$tmp/large.jsonl"
	check "small hit [$dir] runs" run "$tmp/small.jsonl.log" --hits "$tmp/small.jsonl"
	check "small hit [$dir]: type a only" sh -c "grep -q '\"type\":\"a\"' '$tmp/small.jsonl.log' && ! grep -q '\"type\":\"[bc]\"' '$tmp/small.jsonl.log'"
	check "large hit [$dir] runs" run "$tmp/large.jsonl.log" --hits "$tmp/large.jsonl" --reactions "$tmp/falls.json"
	check "large hit [$dir]: type c, stand-up, tracking again" sh -c "grep -q '\"type\":\"c\"' '$tmp/large.jsonl.log' && grep -q '\"phase\":\"transition\"' '$tmp/large.jsonl.log' && tail -1 '$tmp/large.jsonl.log' | grep -q '\"phase\":\"none\"'"
done
printf '{"t":3.0,"segment":"chest","direction":[0,0,1],"impulse":110}\n' >"$tmp/behind.jsonl"
check "the index from build-db is read" run "$tmp/idx.log" --hits "$tmp/behind.jsonl" --reactions "$tmp/index.json"
check "... and its clips are used" grep -q '"clip":"chest_a000_l"' "$tmp/idx.log"

# Determinism: the same input and seed give the same log (the opponent's
# random attacks and the marker noise follow the seed); another seed does not.
det() { "$host" --headless --input fake:punches --seconds 8 --seed "$1" --quiet --log-json "$2"; }
check "punches with the opponent, seed 3" det 3 "$tmp/d1.jsonl"
check "again" det 3 "$tmp/d2.jsonl"
check "seed 4" det 4 "$tmp/d3.jsonl"
h1=$(sha256sum <"$tmp/d1.jsonl" | cut -d' ' -f1)
h2=$(sha256sum <"$tmp/d2.jsonl" | cut -d' ' -f1)
h3=$(sha256sum <"$tmp/d3.jsonl" | cut -d' ' -f1)
[ "$h1" = "$h2" ] && echo "ok   same input and seed, same log ($h1)" || { echo "FAIL logs differ: $h1 $h2"; fail=1; }
[ "$h1" != "$h3" ] && echo "ok   another seed, another log" || { echo "FAIL seed 4 gave the same log"; fail=1; }
check "one log line per 10 ms step" sh -c "[ \$(wc -l <'$tmp/d1.jsonl') = 799 ]"
check "log fields" sh -c "head -1 '$tmp/d1.jsonl' | grep -q '\"walk\":{\"state\":\"none\",\"speed\":0.0000,\"turn\":0.0000' && head -1 '$tmp/d1.jsonl' | grep -q '\"balance\":{\"xcom\":\\[' && head -1 '$tmp/d1.jsonl' | grep -q '\"input_segments\":{\"pelvis\":'"

# Other inputs and outputs: a BVH clip through marker synthesis, the avatar's
# motion as BVH (atomic: nothing left behind by a failed run).
check "BVH input, --record-bvh" "$host" --headless --quiet --input data/motions/cmu/16_47.bvh --no-opponent --log-json "$tmp/b.jsonl" --record-bvh "$tmp/b.bvh"
check "... the recorded BVH has a hierarchy and frames" sh -c "head -1 '$tmp/b.bvh' | grep -q HIERARCHY && grep -q '^Frames: [1-9]' '$tmp/b.bvh'"
check_error "screenshot into a missing folder" 1 "cannot create file: no folder" "$host" --headless --quiet --input fake:idle --seconds 3 --screenshot "$tmp/no/dir/x.png"
check_error "record into a missing folder" 1 "cannot create file" "$host" --headless --quiet --input fake:idle --seconds 3 --record-bvh "$tmp/no/dir/x.bvh"
[ -z "$(ls "$tmp" | grep 'tmp-')" ] && echo "ok   no temporary files left" || { echo "FAIL temporary files left"; fail=1; }
# Live: doppel-fake streams over loopback UDP to the host, which logs it.
port=$((43000 + $$ % 2000))
"$host" --headless --quiet --input "udp://127.0.0.1:$port" --idle-ms 800 --no-opponent --log-json "$tmp/u.jsonl" 2>"$tmp/u.err" &
hpid=$!
sleep 0.5
"$bin/doppel-fake" --performer idle --seconds 3 --udp "127.0.0.1:$port" --realtime >/dev/null 2>&1
if wait $hpid && [ "$(wc -l <"$tmp/u.jsonl")" -gt 250 ]; then echo "ok   udp input logged $(wc -l <"$tmp/u.jsonl") steps"
else echo "FAIL udp input: $(cat "$tmp/u.err")"; fail=1; fi

# Walking in place moves the avatar through the world.
check "walk in place" "$host" --headless --input fake:walk --seconds 6 --no-opponent --quiet --log-json "$tmp/w.jsonl"
check "... walks and travels" sh -c "grep -q '\"walking\":true' '$tmp/w.jsonl' && tail -1 '$tmp/w.jsonl' | grep -q '\"root\":\\[[-0-9.]*,[0-9.]*,[3-9]\\.'"
# A seeded take through the pipeline: the 150 ms marker dropout mid-walk does
# not stop the walk (one walking stretch), and it ends after the gesture.
check "take walk-dropout" "$host" --headless --input fake:walk-dropout --seed 5 --no-opponent --quiet --log-json "$tmp/wd.jsonl"
starts=$(grep -o '"walking":[a-z]*' "$tmp/wd.jsonl" | uniq | grep -c true)
[ "$starts" = 1 ] && echo "ok   walk-dropout: one walking stretch" || { echo "FAIL walk-dropout: $starts walking stretches"; fail=1; }
check "... and it stops" sh -c "tail -1 '$tmp/wd.jsonl' | grep -q '\"walking\":false'"
exit $fail
