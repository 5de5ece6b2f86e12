# HIL payload (inside the VM, busybox sh, cwd /hil): bad frames and state loss
# over a real vcan0 (issue 5, acceptance 3) and the heap probe over CAN
# (acceptance 5). Blocks come back between NAME-BEGIN / NAME-END markers.
#
# A: rcs-fw (real-time clock) with can_inject as its plant: 1,000 good
#    states at 1 kHz with the bad frames of can_inject's schedule and a
#    1,000-frame junk burst between them, then silence: it faults stale_state
#    300 ticks later, so every good state is in the final counts.
# S: the same with good states only, then silence: state loss, stale limit
#    20 ticks.
# B: the 2-link closed loop with rcs-sim for 11 s (lockstep) under the
#    LD_PRELOAD heap probe, can_inject joining it with the same bad frames
#    and burst after 5,000 states.
set -e
cd /hil
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
# the logger keeps every message only if the kernel grants its receive buffer
echo 4194304 > /proc/sys/net/core/rmem_max
block() { echo "$1-BEGIN"; gzip -c "$2" | base64; echo "$1-END"; }

bin/rcs-logger --quiet /tmp/a.lcmlog &
LG=$!
sleep 0.5
# A generous freshness limit: under TCG the 1,000-frame burst takes the
# injector tens of ms to write, a real gap in its good states.
bin/rcs-fw --robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --clock realtime \
    --controller smc_pi_sat --gain feasible --duration 10 --wait-state 10 --stale-ticks 300 2> /tmp/fw_a.txt &
FW=$!
sleep 0.5
bin/can_inject --mode plant --good 1000 --silence-ms 400 --bad 1 > /tmp/inj_a.json
rc=0; wait $FW || rc=$?; echo fw_a_rc=$rc
sleep 0.3
kill -INT $LG; wait $LG || true
block INJ-A /tmp/inj_a.json; block FW-A /tmp/fw_a.txt; block LOG-A /tmp/a.lcmlog

bin/rcs-logger --quiet /tmp/s.lcmlog &
LG=$!
sleep 0.5
bin/rcs-fw --robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --clock realtime \
    --controller smc_pi_sat --gain feasible --duration 10 --wait-state 10 --stale-ticks 20 2> /tmp/fw_s.txt &
FW=$!
sleep 0.5
bin/can_inject --mode plant --good 500 --silence-ms 700 --bad 0 > /tmp/inj_s.json
rc=0; wait $FW || rc=$?; echo fw_s_rc=$rc
sleep 0.3
kill -INT $LG; wait $LG || true
block INJ-S /tmp/inj_s.json; block FW-S /tmp/fw_s.txt; block LOG-S /tmp/s.lcmlog

bin/rcs-logger --quiet /tmp/b.lcmlog &
LG=$!
sleep 0.5
LD_PRELOAD=/hil/heap_probe.so RCS_HEAP_PROBE_OUT=/tmp/heap.txt \
bin/rcs-fw --robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --controller smc_pi_sat \
    --gain feasible --alpha 0.1 --C 5 --phi 0.5 --ki 75 --duration 11 2> /tmp/fw_b.txt &
FW=$!
bin/can_inject --mode junk --after-states 5000 --timeout 200 > /tmp/inj_b.json &
INJ=$!
sleep 0.5
bin/rcs-sim --robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --dbc rcs.dbc \
    --payload-mass 0.147 --payload-inertia 0.0005 --disturbance 0.5,20 --duration 11 --quiet
rc=0; wait $FW || rc=$?; echo fw_b_rc=$rc
wait $INJ || true
sleep 0.3
kill -INT $LG; wait $LG || true
block INJ-B /tmp/inj_b.json; block FW-B /tmp/fw_b.txt; block HEAP-B /tmp/heap.txt; block LOG-B /tmp/b.lcmlog
