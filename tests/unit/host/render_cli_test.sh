#!/bin/sh
# doppel-render end to end: options, bad input, and the three outputs from a
# scripted walk's truth postures (doppel-fake --truth), headless.
#   render_cli_test.sh BIN_DIR   (run from the repository root)
# Exit 77 (skipped) only when EGL gives no OpenGL context at all.
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$bin/doppel-render" --help | grep -q -- "--postures" || fail "--help"
"$bin/doppel-render" >/dev/null 2>"$tmp/err"; [ $? -eq 2 ] || fail "no options: exit 2"
grep -q "postures is required" "$tmp/err" || fail "no options: message"
"$bin/doppel-render" --postures x --out y.png --overlays markers,bogus 2>"$tmp/err"; [ $? -eq 2 ] || fail "bad overlay: exit 2"
grep -q "'bogus' is not markers" "$tmp/err" || fail "bad overlay: message"
"$bin/doppel-render" --postures x --out y.png --view sideways 2>/dev/null; [ $? -eq 2 ] || fail "bad view"
"$bin/doppel-render" --postures x.jsonl 2>"$tmp/err"; [ $? -eq 2 ] || fail "nothing to do"
"$bin/doppel-render" --postures "$tmp/missing.jsonl" --out "$tmp/a.png" 2>"$tmp/err"; [ $? -eq 1 ] || fail "missing file: exit 1"
grep -q "missing.jsonl" "$tmp/err" || fail "missing file: message names it"
printf '{"frame":0,"t":0,"origins":{}}\n' >"$tmp/bad.jsonl"
"$bin/doppel-render" --postures "$tmp/bad.jsonl" --out "$tmp/a.png" 2>"$tmp/err"; [ $? -eq 1 ] || fail "bad posture: exit 1"
grep -q "bad.jsonl:1" "$tmp/err" || fail "bad posture: message names file and line"
[ ! -e "$tmp/a.png" ] || fail "bad input wrote an output"

"$bin/doppel-fake" --performer walk --seconds 1.5 --out "$tmp/m.jsonl" --truth "$tmp/t.jsonl" >/dev/null || fail "doppel-fake"
out=$("$bin/doppel-render" --postures "$tmp/t.jsonl" --out "$tmp/shot.png" --frame 40 --width 320 --height 180 \
	--overlays markers,balance,contacts --markers "$tmp/m.jsonl" --calibration-seconds 2 2>&1)
rc=$?
if [ $rc -ne 0 ]; then
	case $out in *"headless: no EGL"*|*"eglInitialize"*|*"eglCreateContext"*)
		echo "SKIP: no headless OpenGL context: $out"; exit 77 ;;
	esac
	fail "screenshot: $out"
fi
[ "$(head -c 8 "$tmp/shot.png" | od -An -tx1 | tr -d ' ')" = "89504e470d0a1a0a" ] || fail "screenshot is not a PNG"
"$bin/doppel-render" --postures "$tmp/t.jsonl" --strip "$tmp/strip.png" --strip-count 4 --width 160 --height 90 \
	>/dev/null || fail "strip"
[ -s "$tmp/strip.png" ] || fail "strip written"
if command -v ffmpeg >/dev/null; then
	"$bin/doppel-render" --postures "$tmp/t.jsonl" --video "$tmp/walk.mp4" --width 160 --height 90 --no-hud \
		>"$tmp/out" || fail "video"
	grep -q "150 frames" "$tmp/out" || fail "video: $(cat "$tmp/out")"
	[ -s "$tmp/walk.mp4" ] || fail "video written"
	"$bin/doppel-render" --postures "$tmp/t.jsonl" --video "$tmp/odd.mp4" --width 161 --height 90 2>/dev/null
	[ $? -eq 2 ] || fail "odd video size: exit 2"
fi
ls "$tmp" | grep -q tmp && fail "temporary files left: $(ls "$tmp")"
echo "render_cli_test: ok"
