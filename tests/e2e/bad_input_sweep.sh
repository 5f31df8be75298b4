#!/usr/bin/env bash
# Bad-input sweep (issue 16): every program, fed every class of bad input a
# hostile or careless user gives it - empty, truncated, binary, huge and
# non-finite numbers, wrong types, missing and duplicate keys, deep nesting,
# huge dimensions, directories for files, unwritable outputs, overlong
# lines - must answer with a one-line error that names the file (or
# "standard output"), exit 1 or 2, leave an existing output as it was, and
# stay under 512 MB of memory (max RSS, measured with GNU time). Run from the
# repository root: bad_input_sweep.sh BUILD_DIR [MAX_RSS_MB]
set -u
build=$1
max_rss_mb=${2:-512}
host=$build/host fw=$build/firmware calib=$build/calibration-rig/doppel-calib
ms=data/markersets/booth13.json
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0 cases=0 worst=0 worst_case=

# One case: legend, the text the error must contain (the file's name), command...
sweep() {
	local legend=$1 needle=$2; shift 2
	cases=$((cases + 1))
	/usr/bin/time -f %M -o "$tmp/rss" "$@" >"$tmp/out" 2>"$tmp/err" </dev/null
	local rc=$? lines rss
	lines=$(wc -l <"$tmp/err")
	rss=$(tail -n 1 "$tmp/rss" 2>/dev/null || echo 0)
	[[ $rss =~ ^[0-9]+$ ]] || rss=0
	if ((rss > worst)); then worst=$rss worst_case=$legend; fi
	local why=
	((rc == 1 || rc == 2)) || why="exit $rc"
	[[ $lines == 1 ]] || why="$why; $lines lines on stderr"
	grep -qF -- "$needle" "$tmp/err" || why="$why; does not name '$needle'"
	grep -qE 'AddressSanitizer|runtime error|LeakSanitizer' "$tmp/err" && why="$why; sanitizer report"
	((rss <= max_rss_mb * 1024)) || why="$why; max RSS $((rss / 1024)) MB"
	if [[ -n $why ]]; then
		echo "FAIL $legend:$why"
		sed 's/^/     /' "$tmp/err" | head -n 5
		fail=1
	else
		echo "ok   $legend ($((rss / 1024)) MB): $(head -c 200 "$tmp/err")"
	fi
}

# ---- bad files, one per class ----------------------------------------------
b=$tmp/bad
mkdir -p "$b/dir"
: >"$b/empty.json"
printf '{"format":"doppel-markerset","version":1,"name":"bo' >"$b/truncated.json"
printf '\x00\x01\x02\xff\xfe\x7f\x80PK\x03\x04\x89PNG\r\n' >"$b/binary.bin"
printf '{"frame":1,"t":1e400,"markers":[]}\n' >"$b/huge_number.jsonl"
printf '{"frame":1,"t":NaN,"markers":[]}\n' >"$b/nan.jsonl"
printf '{"frame":"one","t":0,"markers":[]}\n' >"$b/wrong_type.jsonl"
printf '{"frame":1,"frame":2,"t":0,"markers":[]}\n' >"$b/duplicate_key.jsonl"
printf '{"frame":1,"t":0}\n' >"$b/missing_key.jsonl"
{ printf '%.0s[' {1..100000}; printf '%.0s]' {1..100000}; echo; } >"$b/deep.json"
head -c 3000000 /dev/zero | tr '\0' ' ' >"$b/overlong.jsonl"
printf 'x\n' >>"$b/overlong.jsonl"
printf 'P5\n20000 20000\n255\n' >"$b/huge.pgm"
printf 'P5\n640 480\n255\nabc' >"$b/truncated.pgm"
# a 20000 x 20000 PNG header (IHDR only, valid CRC), no pixel data
printf '\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x00\x4e\x20\x00\x00\x4e\x20\x08\x00\x00\x00\x00\xd6\x8b\x3e\x45' >"$b/huge.png"
printf 'HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition' >"$b/truncated.bvh"
printf 'HIERARCHY\nROOT Hips\n{\n OFFSET 1e400 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n' >"$b/huge.bvh"
printf 'HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: 1000000000\nFrame Time: 0.01\n0 0 0\n' >"$b/many_frames.bvh"
sed 's/"width": 640,/"width": 30000, "height_": 1,/' tests/fixtures/calibration/good_booth.json >"$b/huge_dims_calib.json"

# ---- good inputs the bad ones are mixed with --------------------------------
g=$tmp/good
mkdir -p "$g"
"$host/doppel-fake" --performer idle --seconds 1 --out "$g/m.jsonl" --truth "$g/t.jsonl" 2>/dev/null
"$host/doppel-solve" --quiet --in "$g/m.jsonl" --out "$g/s.jsonl" 2>/dev/null
"$fw/doppel-sim-booth" --out "$g/booth" --seconds 0.05 >/dev/null 2>&1
"$calib" board --out "$g/board" >/dev/null 2>&1
echo keep >"$tmp/keep"

# ---- doppel-solve ------------------------------------------------------------
for f in empty.json truncated.json binary.bin huge_number.jsonl nan.jsonl wrong_type.jsonl duplicate_key.jsonl \
	missing_key.jsonl deep.json overlong.jsonl; do
	sweep "doppel-solve --in $f" "$f" "$host/doppel-solve" --quiet --in "$b/$f" --out "$tmp/keep"
done
sweep "doppel-solve --in a directory" "dir" "$host/doppel-solve" --in "$b/dir" --out "$tmp/keep"
for f in empty.json truncated.json binary.bin deep.json duplicate_key.jsonl; do
	sweep "doppel-solve --markerset $f" "$f" "$host/doppel-solve" --markerset "$b/$f" --in "$g/m.jsonl" --out "$tmp/keep"
done
sweep "doppel-solve --out in a missing folder" "none/s.jsonl" "$host/doppel-solve" --quiet --in "$g/m.jsonl" --out "$tmp/none/s.jsonl"
sweep "doppel-solve to a full disk" "standard output" sh -c "'$host/doppel-solve' --quiet --in '$g/m.jsonl' >/dev/full"
sweep "doppel-solve --height nan" "--height" "$host/doppel-solve" --height nan --in "$g/m.jsonl"

# ---- doppel-fake -------------------------------------------------------------
for f in empty.json binary.bin huge_number.jsonl nan.jsonl wrong_type.jsonl deep.json overlong.jsonl; do
	sweep "doppel-fake --replay $f" "$f" "$host/doppel-fake" --replay "$b/$f" --out "$tmp/keep"
done
for f in empty.json truncated.bvh binary.bin huge.bvh many_frames.bvh; do
	sweep "doppel-fake --bvh $f" "$f" "$host/doppel-fake" --bvh "$b/$f" --out "$tmp/keep"
done
sweep "doppel-fake --bvh a directory" "dir" "$host/doppel-fake" --bvh "$b/dir" --out "$tmp/keep"
sweep "doppel-fake --seconds 1e300" "--seconds" "$host/doppel-fake" --performer idle --seconds 1e300 --out "$tmp/keep"

# ---- doppel-eval -------------------------------------------------------------
for f in empty.json binary.bin huge_number.jsonl wrong_type.jsonl deep.json overlong.jsonl; do
	sweep "doppel-eval --truth $f" "$f" "$host/doppel-eval" --truth "$b/$f" --solved "$g/s.jsonl"
done

# ---- doppel-body-shape -------------------------------------------------------
sweep "doppel-body-shape --dir missing" "none" "$host/doppel-body-shape" --dir "$tmp/none"
sweep "doppel-body-shape --jointmap binary" "binary.bin" "$host/doppel-body-shape" --jointmap "$b/binary.bin"
sweep "doppel-body-shape --inc in a missing folder" "none/x.inc" "$host/doppel-body-shape" --inc "$tmp/none/x.inc"

# ---- doppel-recon --------------------------------------------------------------
recon=("$fw/doppel-recon" --markerset "$ms" --frames "$g/booth" --out "$tmp/keep")
for f in empty.json truncated.json binary.bin deep.json huge_dims_calib.json; do
	sweep "doppel-recon --calib $f" "$f" "${recon[@]}" --calib "$b/$f"
done
sweep "doppel-recon --calib a directory" "dir" "${recon[@]}" --calib "$b/dir"
for f in empty.json truncated.json binary.bin deep.json; do
	sweep "doppel-recon --markerset $f" "$f" "$fw/doppel-recon" --calib "$g/booth/calibration.json" --markerset "$b/$f" \
		--frames "$g/booth" --out "$tmp/keep"
done
mkdir -p "$tmp/hugeframes/cam0" "$tmp/hugeframes/cam1" "$tmp/hugeframes/cam2"
for c in 0 1 2; do cp "$b/huge.pgm" "$tmp/hugeframes/cam$c/000000.pgm"; done
sweep "doppel-recon, 20000x20000 frames" "000000.pgm" "$fw/doppel-recon" --calib "$g/booth/calibration.json" \
	--markerset "$ms" --frames "$tmp/hugeframes" --out "$tmp/keep"
sweep "doppel-recon --out to a full disk" "standard output" sh -c "'$fw/doppel-recon' --calib '$g/booth/calibration.json' --markerset '$ms' --frames '$g/booth' --out - >/dev/full"

# ---- doppel-sim-booth -----------------------------------------------------------
# /proc refuses new folders even to root (CI runs as root, where chmod does not bind).
sweep "doppel-sim-booth into an unwritable place" "/proc/doppel-booth" "$fw/doppel-sim-booth" --out /proc/doppel-booth --seconds 0.02
sweep "doppel-sim-booth --out a file" "keep" "$fw/doppel-sim-booth" --out "$tmp/keep" --seconds 0.02
long=$tmp/$(printf 'd%.0s' {1..200})/$(printf 'e%.0s' {1..200})/$(printf 'f%.0s' {1..200})
mkdir -p "$long"
sweep "doppel-blobs, a 600-character path" "ffffffffff.pgm" "$fw/doppel-blobs" "$long/$(printf 'f%.0s' {1..200}).pgm"

# ---- doppel-blobs --------------------------------------------------------------
for f in empty.json binary.bin huge.pgm huge.png truncated.pgm; do
	sweep "doppel-blobs $f" "$f" "$fw/doppel-blobs" "$b/$f"
done
sweep "doppel-blobs a directory" "dir" "$fw/doppel-blobs" "$b/dir"
sweep "doppel-blobs to a full disk" "standard output" sh -c "'$fw/doppel-blobs' '$g/booth/cam0/000000.pgm' >/dev/full"

# ---- doppel-calib --------------------------------------------------------------
for f in empty.json binary.bin huge.pgm huge.png truncated.pgm; do
	sweep "doppel-calib detect $f" "$f" "$calib" detect "$b/$f"
done
sweep "doppel-calib detect a directory" "dir" "$calib" detect "$b/dir"
sweep "doppel-calib detect to a full disk" "standard output" sh -c "'$calib' detect '$g/booth/cam0/000000.pgm' >/dev/full"
for f in empty.json truncated.json binary.bin deep.json huge_dims_calib.json; do
	sweep "doppel-calib check --calibration $f" "$f" "$calib" check --calibration "$b/$f" --board "$g/board.json" \
		--frames "$g/booth"
done
for f in empty.json truncated.json binary.bin deep.json; do
	sweep "doppel-calib solve --board $f" "$f" "$calib" solve --board "$b/$f" --frames "$g/booth" --out "$tmp/keep"
done
sweep "doppel-calib board --preview too large" "big.png" "$calib" board --rows 24 --cols 24 --tag-size 100 \
	--preview-px-per-mm 10 --out "$tmp/big"

# ---- doppel-capd ---------------------------------------------------------------
# Configuration files of each class (--check-config validates and exits), then
# the files the daemon reads at start (it must refuse them before streaming),
# then its outputs. The runs that get that far stream 1 frame to a port no one
# listens on.
capd=$fw/doppel-capd
printf '[camera\nfps = 100\n' >"$b/truncated.conf"
printf '[camera]\nfps = abc\n' >"$b/wrong_type.conf"
printf '[camera]\nfps = 1e400\n' >"$b/huge_number.conf"
printf '[camera]\nfps = 100\nfps = 100\n' >"$b/duplicate_key.conf"
printf '[camera]\nframes_per_second = 100\n' >"$b/unknown_key.conf"
{ printf '[camera]\nsource = '; head -c 300 /dev/zero | tr '\0' x; echo; } >"$b/overlong_line.conf"
for f in truncated.conf binary.bin wrong_type.conf huge_number.conf duplicate_key.conf unknown_key.conf \
	overlong_line.conf overlong.jsonl; do
	sweep "doppel-capd --config $f" "$f" "$capd" --config "$b/$f" --check-config
done
sweep "doppel-capd --config a directory" "dir" "$capd" --config "$b/dir" --check-config
long=$tmp/$(printf 'a%.0s' {1..200})/$(printf 'b%.0s' {1..200})/$(printf 'c%.0s' {1..200})
sweep "doppel-capd --config, a 600-character path" "--config" "$capd" --config "$long.conf" --check-config
run_capd=("$capd" --dest 127.0.0.1:9 --max-frames 1 --log-level error)
for f in empty.json truncated.json binary.bin deep.json huge_dims_calib.json; do
	sweep "doppel-capd --calibration $f" "$f" "${run_capd[@]}" --calibration "$b/$f" --out-jsonl "$tmp/keep"
done
sweep "doppel-capd --calibration a directory" "dir" "${run_capd[@]}" --calibration "$b/dir"
for f in empty.json truncated.json binary.bin deep.json; do
	sweep "doppel-capd vision.markerset $f" "$f" "${run_capd[@]}" --set "vision.markerset=$b/$f"
done
for f in empty.json binary.bin truncated.json; do
	sweep "doppel-capd --replay $f" "$f" "$capd" --replay "$b/$f" --dest 127.0.0.1:9 --max-frames 1
done
sweep "doppel-capd --replay a directory" "dir" "$capd" --replay "$b/dir" --dest 127.0.0.1:9 --max-frames 1
sweep "doppel-capd --frames a missing folder" "nope" "${run_capd[@]}" --camera images --frames "$b/nope"
sweep "doppel-capd --record to a directory" "dir" "${run_capd[@]}" --record "$b/dir"
sweep "doppel-capd --out-jsonl in a missing folder" "nope" "${run_capd[@]}" --out-jsonl "$b/nope/m.jsonl"
sweep "doppel-capd --out-jsonl to a full disk" "/dev/full" "${run_capd[@]}" --out-jsonl /dev/full
sweep "doppel-capd --write-calibration, a 600-character path" "--write-calibration" "${run_capd[@]}" \
	--write-calibration "$long.json"
sweep "doppel-capd --control with a missing key" "nope.key" "${run_capd[@]}" --control 127.0.0.1:0 \
	--key "$b/nope.key"
sweep "doppel-capd --fps 1e400" "camera.fps" "$capd" --fps 1e400 --check-config
sweep "doppel-capd --dest port 99999" "99999" "$capd" --dest 127.0.0.1:99999 --max-frames 1
sweep "doppel-capd an unknown option" "--bogus" "$capd" --bogus
sweep "doppel-capctl --key binary" "binary.bin" "$fw/doppel-capctl" --key "$b/binary.bin" status
sweep "doppel-capctl --key a directory" "dir" "$fw/doppel-capctl" --key "$b/dir" status
sweep "doppel-capctl an unknown command" "dance" "$fw/doppel-capctl" dance
[[ -c /dev/full ]] || { echo "FAIL /dev/full is no longer a device (a program renamed over it)"; fail=1; }

# ---- doppel-host ----------------------------------------------------------------
dh=("$host/doppel-host" --headless --no-opponent --no-walk)
for f in empty.json truncated.json binary.bin huge_number.jsonl nan.jsonl wrong_type.jsonl duplicate_key.jsonl \
	missing_key.jsonl deep.json overlong.jsonl; do
	sweep "doppel-host --input $f" "$f" "${dh[@]}" --input "$b/$f" --log-json "$tmp/keep"
done
for f in truncated.bvh huge.bvh many_frames.bvh; do
	sweep "doppel-host --input $f" "$f" "${dh[@]}" --input "$b/$f" --log-json "$tmp/keep"
done
sweep "doppel-host --input a directory" "dir" "${dh[@]}" --input "$b/dir" --log-json "$tmp/keep"
for f in empty.json truncated.json binary.bin deep.json; do
	sweep "doppel-host --markerset $f" "$f" "${dh[@]}" --input fake:idle --seconds 1 --markerset "$b/$f" \
		--log-json "$tmp/keep"
	[[ $f == empty.json ]] && continue # no hits: a valid file
	sweep "doppel-host --hits $f" "$f" "${dh[@]}" --input fake:idle --seconds 1 --hits "$b/$f" --log-json "$tmp/keep"
done
sweep "doppel-host --log-json in a missing folder" "nope" "${dh[@]}" --input fake:idle --seconds 1 \
	--log-json "$b/nope/log.jsonl"
sweep "doppel-host --record-bvh to a full disk" "/dev/full" "${dh[@]}" --input fake:idle --seconds 1 \
	--record-bvh /dev/full
sweep "doppel-host --input udp:// a bad address" "udp://" "${dh[@]}" --input udp://300.1.2.3:5000 --log-json "$tmp/keep"
sweep "doppel-host --size 100000x100000" "--size" "${dh[@]}" --input fake:idle --size 100000x100000 \
	--screenshot "$tmp/keep"
sweep "doppel-host an unknown option" "--bogus" "$host/doppel-host" --bogus
[[ -c /dev/full ]] || { echo "FAIL /dev/full is no longer a device (a program renamed over it)"; fail=1; }

# ---- doppel-render --------------------------------------------------------------
for f in empty.json truncated.json binary.bin huge_number.jsonl nan.jsonl wrong_type.jsonl deep.json overlong.jsonl; do
	sweep "doppel-render --postures $f" "$f" "$host/doppel-render" --postures "$b/$f" --out "$tmp/keep"
done
sweep "doppel-render --postures a directory" "dir" "$host/doppel-render" --postures "$b/dir" --out "$tmp/keep"
sweep "doppel-render --out in a missing folder" "nope" "$host/doppel-render" --postures "$g/s.jsonl" \
	--out "$b/nope/shot.png"
sweep "doppel-render --width 100000" "--width" "$host/doppel-render" --postures "$g/s.jsonl" --out "$tmp/keep" \
	--width 100000

if [[ $(cat "$tmp/keep") != keep ]]; then
	echo "FAIL an existing output was changed by a failing run"
	fail=1
fi
echo "bad-input sweep: $cases cases, largest max RSS $((worst / 1024)) MB ($worst_case), limit $max_rss_mb MB"
exit $fail
