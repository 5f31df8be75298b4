# cmake -DCAPD=doppel-capd [-DEMULATOR=qemu;...] -DOUT=capd.conf -DDATA=/usr/share/doppel
#   -P gen_box_config.cmake
# Writes the box's default capd.conf: the daemon's --print-config (every key
# with its default and documentation) with the values a booth box needs.
execute_process(COMMAND ${EMULATOR} ${CAPD} --print-config
  OUTPUT_VARIABLE conf RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "doppel-capd --print-config failed (${rc})")
endif()
# key in section -> value. Each replacement must hit exactly once, so a key
# renamed in the daemon's table breaks the build instead of the box.
set(edits
  "camera|backend|flex3"
  "camera|payload|stripes"
  "vision|calibration|/var/lib/doppel/calibration.json"
  "vision|markerset|${DATA}/markersets/booth13.json"
  "control|key_file|/etc/doppel/capd.key"
  "bus|backend|socketcan"
  "frames|realtime_priority|50")
foreach(e ${edits})
  string(REPLACE "|" ";" parts "${e}")
  list(GET parts 0 sec)
  list(GET parts 1 key)
  list(GET parts 2 val)
  string(FIND "${conf}" "[${sec}]\n" at)
  if(at LESS 0)
    message(FATAL_ERROR "gen_box_config: no [${sec}] section")
  endif()
  string(SUBSTRING "${conf}" 0 ${at} head)
  string(SUBSTRING "${conf}" ${at} -1 tail)
  # the key's line within this section (before the next '[')
  string(FIND "${tail}" "\n[" next)
  if(next LESS 0)
    set(section "${tail}")
    set(rest "")
  else()
    string(SUBSTRING "${tail}" 0 ${next} section)
    string(SUBSTRING "${tail}" ${next} -1 rest)
  endif()
  string(REGEX MATCH "\n${key} = [^\n]*" found "${section}")
  if(NOT found)
    message(FATAL_ERROR "gen_box_config: no key ${sec}.${key}")
  endif()
  string(REPLACE "${found}" "\n${key} = ${val}" section "${section}")
  set(conf "${head}${section}${rest}")
endforeach()
file(WRITE ${OUT}.tmp "# Box defaults (doppel-box package): flex3 cameras (stripes), the calibration\n# in /var/lib/doppel, the key in /etc/doppel, the booth bus on can0, SCHED_FIFO 50
# (the unit allows it). The sync stays 'sim' (free-running\n# cameras) until the sync line is wired and named: sync.backend = gpiod with\n# sync.chip, sync.sync_line and sync.strobe_line (docs/BOOTH.md, 'Sync and strobe').\n${conf}")
file(RENAME ${OUT}.tmp ${OUT})
