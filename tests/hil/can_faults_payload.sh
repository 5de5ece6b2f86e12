# HIL payload (inside the VM, busybox sh, cwd /hil): bad frames and state loss
# over a real vcan0 and the heap probe over CAN.
# Blocks come back between NAME-BEGIN / NAME-END markers.
#
# A: rcs-fw (real-time clock) with can_inject as its plant: 1,000 good
#    states at 1 kHz with the bad frames of can_inject's schedule and a
#    1,000-frame junk burst between them, then silence: it faults stale_state
#    300 ticks later, so every good state is in the final counts.
# S: the same with good states only, then 100 states of silence: state loss,
#    stale limit 20 ticks; then 200 states more (seq 600..799), whose seq and
#    plant time the firmware must take as the plant's, then 700 ms of silence.
# B: the 2-link closed loop with rcs-sim for 11 s (lockstep) under the
#    LD_PRELOAD heap probe, can_inject joining it with the same bad frames
#    and burst after 5,000 states.
# The firmware and the plant are the shell functions fw and sim of
# /hil/scenario.sh (the 11 s arm2_pi_sat scenario over vcan0, written by the
# test from host/scenarios); A and S take fw with the realtime clock.
set -e
cd /hil
. /hil/scenario.sh
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
# the logger keeps every message only if the kernel grants its receive buffer
echo 4194304 > /proc/sys/net/core/rmem_max

# One phase with can_inject as the plant: NAME STALE_TICKS then can_inject's arguments.
plant_phase() {
    name=$1; stale=$2; shift 2
    rm -f /tmp/$name.lcmlog
    bin/rcs-logger --quiet /tmp/$name.lcmlog &
    LG=$!
    until [ -e /tmp/$name.lcmlog ] || ! kill -0 $LG 2>/dev/null; do sleep 0.02; done   # rcs-logger creates its file once it listens
    fw --clock realtime --duration 10 --wait-state 10 --stale-ticks $stale ${FWX:-} 2> /tmp/fw_$name.txt &
    FW=$!
    sleep 0.5
    bin/can_inject --mode plant "$@" > /tmp/inj_$name.json
    rc=0; wait $FW || rc=$?; echo fw_${name}_rc=$rc
    sleep 0.05   # the last datagrams through the loopback; the logger drains its socket on SIGINT
    kill -INT $LG; wait $LG || true
    N=$(echo $name | tr a-z A-Z)
    hil-block INJ-$N /tmp/inj_$name.json; hil-block FW-$N /tmp/fw_$name.txt; hil-block LOG-$N /tmp/$name.lcmlog
}

# A generous freshness limit for A: under TCG the 1,000-frame burst takes the
# injector tens of ms to write, a real gap in its good states; and no
# link_quality fault (TCG starves the loop: measured 507 of 1,079 bridged)
FWX="--link-quality-min 0" plant_phase a 300 --good 1000 --silence-ms 400 --bad 1
plant_phase s 20 --good 500 --silence-ms 100 --resume 200 --tail-ms 700 --bad 0

# B's firmware waits up to 30 s for a state (rcs-run's VM lockstep timeout):
# the junk burst lands in its queue ahead of the next state, and under TCG on
# a loaded host working through it has taken longer than 2 s of wall time.
rm -f /tmp/b.lcmlog
bin/rcs-logger --quiet /tmp/b.lcmlog &
LG=$!
until [ -e /tmp/b.lcmlog ] || ! kill -0 $LG 2>/dev/null; do sleep 0.02; done   # rcs-logger creates its file once it listens
(export LD_PRELOAD=/hil/heap_probe.so RCS_HEAP_PROBE_OUT=/tmp/heap.txt; fw) 2> /tmp/fw_b.txt &
FW=$!
bin/can_inject --mode junk --after-states 5000 --timeout 200 > /tmp/inj_b.json &
INJ=$!
sleep 0.5
sim --quiet
rc=0; wait $FW || rc=$?; echo fw_b_rc=$rc
wait $INJ || true
sleep 0.05
kill -INT $LG; wait $LG || true
hil-block INJ-B /tmp/inj_b.json; hil-block FW-B /tmp/fw_b.txt; hil-block HEAP-B /tmp/heap.txt; hil-block LOG-B /tmp/b.lcmlog
