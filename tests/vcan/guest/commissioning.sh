#!/bin/sh
# The commissioning chain over SocketCAN, in the vcan test's guest (busybox sh): the rigmpc binary
# serves a perturbed plant as the rig node on vcan0, then check, identify --write and run with the
# written config, each a separate process as on a rig. The identification over CAN must recover what
# the same experiments give in process on the same plant (A0 and tau within 3 %, the operating speed
# within 0.02 V), and the MPC with the written config must settle every step of steps_large in
# < 0.5 s. Prints RIGMPC-VCAN lines; exit 0 when every check passes.
#   commissioning.sh RIG_PLANT CONTROLLER_PLANT SHARE_DIR   (can:vcan0 can:vcan0 /share/rigmpc; over
#   UDP the two ends of one link, to try the script on a host without vcan)
rig_plant=$1
iface=$2
share=$3
work=/tmp/commissioning
mkdir -p "$work"
fails=0
# The shipped config with a lockstep reply timeout for qemu's software CPU on a loaded host (the
# shipped 20 ms suits a real bus, not a guest that may stall for longer).
sed 's/^\(  lockstep_reply_timeout:\) [0-9.]*/\1 0.5/' "$share/rig.yaml" > "$share/rig_vcan.yaml"
grep -q 'lockstep_reply_timeout: 0.5' "$share/rig_vcan.yaml" || { echo "RIGMPC-VCAN: FAIL no lockstep_reply_timeout in rig.yaml"; exit 1; }
ok() { echo "RIGMPC-VCAN: ok   $*"; }
fail() { echo "RIGMPC-VCAN: FAIL $*"; fails=$((fails + 1)); }
tail_of() { echo "RIGMPC-VCAN: --- $1"; tail -n "${2:-15}" "$1" | sed 's/^/RIGMPC-VCAN: | /'; }

rigmpc emulate --plant "$rig_plant" --clock lockstep --config "$share/plants/perturbed.yaml" \
  --rig-config "$share/rig_vcan.yaml" --idle-exit 20 > "$work/emulate.log" 2>&1 &
node=$!
sleep 1
link="--plant $iface --clock lockstep"

if rigmpc check $link --config "$share/rig_vcan.yaml" > "$work/check.log" 2>&1; then
  ok "rigmpc check over $iface: $(grep 'check:' "$work/check.log" | tail -n 1)"
else
  fail "rigmpc check over $iface"; tail_of "$work/check.log" 30
fi

if rigmpc identify $link --experiment step --config "$share/rig_vcan.yaml" --json "$work/can.json" \
     --write "$work/rig.yaml" --out "$work/logs" > "$work/identify.log" 2>&1; then
  ok "rigmpc identify --plant $iface --experiment step --write"
else
  fail "rigmpc identify over $iface"; tail_of "$work/identify.log"
fi
rigmpc identify --plant emulator --experiment step --config "$share/rig.yaml" \
  --emulator-config "$share/plants/perturbed.yaml" --json "$work/local.json" --out "$work/local" \
  > "$work/local.log" 2>&1 || { fail "the in-process reference identification"; tail_of "$work/local.log"; }

# name A0 tau op_speed per model, from the pretty-printed JSON (one key per line, keys sorted).
models() {
  awk -F': ' '/"validation"/ {exit}
    /"A0"/ {a = $2} /"name"/ {n = $2} /"op_speed"/ {o = $2}
    /"tau"/ {gsub(/[",]/, "", n); gsub(/,/, "", a); gsub(/,/, "", o); gsub(/,/, "", $2); print n, a, $2, o}' "$1"
}
models "$work/can.json" > "$work/can.txt"
models "$work/local.json" > "$work/local.txt"
if [ "$(wc -l < "$work/can.txt")" -eq 4 ] && [ "$(wc -l < "$work/local.txt")" -eq 4 ]; then
  while read -r name a tau op; do
    set -- $(grep "^$name " "$work/local.txt")
    verdict=$(awk -v a="$a" -v t="$tau" -v o="$op" -v ra="$2" -v rt="$3" -v ro="$4" 'BEGIN {
      da = a / ra - 1; dt = t / rt - 1; dop = o - ro
      ok = (da < 0.03 && da > -0.03 && dt < 0.03 && dt > -0.03 && dop < 0.02 && dop > -0.02)
      printf "%s A0 %.3f (in process %.3f), tau %.4f (%.4f), op %.4f (%.4f)", ok ? "ok" : "off", a, ra, t, rt, o, ro }')
    case $verdict in
      ok*) ok "$name over CAN: ${verdict#ok }" ;;
      *) fail "$name over CAN: ${verdict#off }" ;;
    esac
  done < "$work/can.txt"
else
  fail "four models from each identification"; cat "$work/can.txt" "$work/local.txt"
fi

if rigmpc run $link --config "$work/rig.yaml" --scenario steps_large --json "$work/run.json" --quiet \
     > "$work/run.log" 2>&1; then
  settling=$(grep '"settling_s"' "$work/run.json" | sed 's/.*: *//; s/,//' | tr '\n' ' ')
  slow=$(echo "$settling" | awk '{n = 0; for (i = 1; i <= NF; i++) if ($i == "null" || $i + 0 >= 0.5) n++; print n}')
  steps=$(echo "$settling" | wc -w)
  if [ "$steps" -eq 4 ] && [ "$slow" -eq 0 ]; then
    ok "rigmpc run with the identified config over $iface: settling $settling s"
  else
    fail "rigmpc run with the identified config: settling $settling s ($steps steps)"
  fi
else
  fail "rigmpc run with the identified config over $iface"; tail_of "$work/run.log"
fi

kill "$node" 2>/dev/null
wait "$node"
echo "RIGMPC-VCAN: the rig node: $(tail -n 1 "$work/emulate.log")"
[ "$fails" -eq 0 ]
