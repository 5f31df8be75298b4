#!/bin/sh
# doppel-host in its GLFW window (under Xvfb): it opens, plays a fake
# performer with the opponent, shows a picture on the X screen (captured
# with ffmpeg's x11grab: not blank), and on SIGINT closes the window and
# still writes its log. Skips (77) without xvfb-run.
# usage: app_window_test.sh BINDIR   (run from the repository root)
set -u
command -v xvfb-run >/dev/null || { echo "skip: xvfb-run is not installed (apt-get install xvfb)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/run.sh" <<EOS
"$1/doppel-host" --input fake:punches --seconds 4 --size 640x360 --log-json "$tmp/win.jsonl" 2>"$tmp/err" &
pid=\$!
sleep 5
if command -v ffmpeg >/dev/null; then
	ffmpeg -v error -y -f x11grab -video_size 640x360 -i "\$DISPLAY" -frames:v 1 "$tmp/screen.png" 2>"$tmp/grab.err"
fi
kill -INT \$pid
wait \$pid
EOS
xvfb-run -a -s "-screen 0 800x600x24" timeout 30 sh "$tmp/run.sh"
fail=0
n=$(wc -l <"$tmp/win.jsonl" 2>/dev/null || echo 0)
if [ "$n" -gt 200 ] && grep -q "pictures dropped before the renderer" "$tmp/err"; then
	echo "ok   window run logged $n steps and closed cleanly on SIGINT"
else
	echo "FAIL window run: $n log lines"; cat "$tmp/err"; fail=1
fi
if [ -e "$tmp/screen.png" ]; then
	range=$(ffmpeg -v error -i "$tmp/screen.png" -vf signalstats,metadata=print:file=- -f null - 2>/dev/null |
		awk -F= '/YMIN/ { lo = $2 } /YMAX/ { hi = $2 } END { print hi - lo }')
	if [ "${range:-0}" -ge 100 ]; then echo "ok   the window shows a picture (luma range $range)"
	else echo "FAIL the window looks blank (luma range ${range:-?})"; fail=1; fi
elif command -v ffmpeg >/dev/null; then
	echo "FAIL no screen capture: $(cat "$tmp/grab.err")"; fail=1
fi
exit $fail
