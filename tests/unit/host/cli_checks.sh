# cli_checks.sh - the check helpers the host tools' shell tests share
# (cli_test.sh, host_cli_test.sh). Sourced after $tmp is made; sets fail=1
# on a failed check.
fail=0
check() { # legend, then the command; must succeed
	legend=$1; shift
	if "$@" >"$tmp/out" 2>"$tmp/err"; then echo "ok   $legend"; else
		echo "FAIL $legend (exit $?)"; cat "$tmp/out" "$tmp/err"; fail=1; fi
}
check_error() { # legend, expected exit code, text the one-line error must contain, command
	legend=$1 code=$2 text=$3; shift 3
	"$@" >"$tmp/out" 2>"$tmp/err"; rc=$?
	lines=$(wc -l <"$tmp/err")
	if [ "$rc" = "$code" ] && grep -q -- "$text" "$tmp/err" && [ "$lines" = 1 ]; then
		echo "ok   $legend: $(cat "$tmp/err")"
	else
		echo "FAIL $legend: exit $rc (want $code), $lines lines, want '$text':"; cat "$tmp/err"; fail=1
	fi
}
