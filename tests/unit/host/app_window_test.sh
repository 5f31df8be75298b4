#!/bin/sh
# doppel-host in its GLFW window (under Xvfb): it opens, plays a fake
# performer with the opponent, and on SIGINT closes the window and still
# writes its log. Skips (77) without xvfb-run.
# usage: app_window_test.sh BINDIR   (run from the repository root)
set -u
command -v xvfb-run >/dev/null || { echo "skip: xvfb-run is not installed (apt-get install xvfb)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
xvfb-run -a -s "-screen 0 800x600x24" timeout -s INT 8 "$1/doppel-host" --input fake:punches --seconds 4 \
	--size 640x360 --log-json "$tmp/win.jsonl" 2>"$tmp/err"
n=$(wc -l <"$tmp/win.jsonl" 2>/dev/null || echo 0)
if [ "$n" -gt 200 ] && grep -q "pictures dropped before the renderer" "$tmp/err"; then
	echo "ok   window run logged $n steps and closed cleanly"; exit 0
fi
echo "FAIL window run: $n log lines"; cat "$tmp/err"; exit 1
