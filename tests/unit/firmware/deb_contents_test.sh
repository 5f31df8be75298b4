#!/bin/sh
# The box package: cpack builds doppel-box_*.deb from this build, and
# dpkg-deb -c lists the unit, the udev rules, the default configuration and
# the daemon; the control scripts are there and the configuration is a
# conffile. Skips (77) when this build has no doppel-capd (no package).
# usage: deb_contents_test.sh BUILD_DIR
set -u
build=$1
if [ ! -f "$build/CPackConfig.cmake" ]; then
  echo "SKIP: no CPackConfig.cmake in $build (this build has no doppel-capd target)"
  exit 77
fi
command -v dpkg-deb >/dev/null || { echo "SKIP: no dpkg-deb"; exit 77; }
out=$(mktemp -d "$build/deb-test.XXXXXX") || exit 1
trap 'rm -rf "$out"' EXIT
if ! (cd "$out" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$out" >cpack.log 2>&1); then
  echo "FAIL: cpack failed:"; cat "$out/cpack.log"; exit 1
fi
deb=$(ls "$out"/doppel-box_*.deb 2>/dev/null | head -n 1)
[ -n "$deb" ] || { echo "FAIL: no doppel-box_*.deb in $out"; ls "$out"; exit 1; }
list=$(dpkg-deb -c "$deb") || { echo "FAIL: dpkg-deb -c $deb"; exit 1; }
fail=0
for f in ./usr/bin/doppel-capd ./lib/systemd/system/doppel-capd.service \
         ./lib/udev/rules.d/60-doppel.rules ./etc/doppel/capd.conf \
         ./usr/share/doppel/markersets/booth13.json ./usr/share/doc/doppel-box/BOOTH.md; do
  if ! printf '%s\n' "$list" | awk '{print $6}' | grep -qx "$f"; then
    echo "FAIL: $f missing from $(basename "$deb")"; fail=1
  fi
done
ctl=$out/control
dpkg-deb -e "$deb" "$ctl" || { echo "FAIL: dpkg-deb -e"; exit 1; }
for s in postinst prerm postrm conffiles; do
  [ -f "$ctl/$s" ] || { echo "FAIL: control file $s missing"; fail=1; }
done
grep -qx /etc/doppel/capd.conf "$ctl/conffiles" || { echo "FAIL: capd.conf is not a conffile"; fail=1; }
# The packed configuration is the box's: flex3 cameras sending stripes,
# files where the unit lets the daemon write.
dpkg-deb --fsys-tarfile "$deb" | tar -xO ./etc/doppel/capd.conf > "$out/capd.conf"
for want in "backend = flex3" "payload = stripes" "calibration = /var/lib/doppel/calibration.json" \
            "key_file = /etc/doppel/capd.key" "backend = socketcan"; do
  grep -qx "$want" "$out/capd.conf" || { echo "FAIL: capd.conf lacks '$want'"; fail=1; }
done
[ $fail -eq 0 ] && echo "ok: $(basename "$deb"): $(printf '%s\n' "$list" | wc -l) entries"
exit $fail
