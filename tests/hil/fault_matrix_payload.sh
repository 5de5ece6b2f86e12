# HIL payload (inside the VM, busybox sh, cwd /hil): the fault matrix of
# issue 7 for the 2-link arm (smc_pi_sat, the paper's scenario) over a real
# vcan0 (CAN FD frames of rcs.dbc): rcs-sim injects each fault on the state
# frames it sends (--inject-*), rcs-fw runs over CAN, everything else is on
# LCM on the VM's loopback, recorded by rcs-logger. Per cell NAME the log,
# both programs' stderr come back between LOG-NAME-BEGIN/END, FW-NAME-..,
# SIM-NAME-.. (gzip + base64) and the exit codes as "rc NAME fw=.. sim=..".
# Lockstep cells run 1.5 s of plant time; bus_off runs on the 1 kHz real-time
# clock (lockstep gives the firmware no clock for its freshness check). Under
# TCG the VM cannot keep a 1 kHz loop (measured: ~1,200 of 1,500 plant ticks
# overran); at 100 Hz the paper's controller is unstable (joint_limit before
# the bus-off, measured), so the tick bound is asserted only without overruns.
set -e
cd /hil
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
echo 4194304 > /proc/sys/net/core/rmem_max
block() { echo "$1-BEGIN"; gzip -c "$2" | base64; echo "$1-END"; }

FW_ARGS="--robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --controller smc_pi_sat \
 --gain feasible --alpha 0.1 --C 5,5 --phi 0.5,0.5 --ki 75,75 --from-xy 0,0.3 --to-xy 0.3554,0 --elbow pos --tf 3"
SIM_ARGS="--robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --dbc rcs.dbc \
 --payload-mass 0.147 --payload-inertia 0.0005 --disturbance 0.5,20 --start-xy 0,0.3 --elbow pos"

cell() {   # NAME CLOCK DURATION SIM-INJECT-ARGS...
    name=$1; clock=$2; dur=$3; shift 3
    bin/rcs-logger --quiet /tmp/$name.lcmlog &
    LG=$!
    sleep 0.3
    bin/rcs-fw $FW_ARGS --clock $clock --duration $dur ${FWX:-} 2> /tmp/fw_$name.txt &
    FW=$!
    sleep 0.3
    src=0; bin/rcs-sim $SIM_ARGS --clock $clock --duration $dur "$@" 2> /tmp/sim_$name.txt || src=$?
    frc=0; wait $FW || frc=$?
    sleep 0.3
    kill -INT $LG; wait $LG || true
    echo "rc $name fw=$frc sim=$src"
    block LOG-$name /tmp/$name.lcmlog; block FW-$name /tmp/fw_$name.txt; block SIM-$name /tmp/sim_$name.txt
    rm -f /tmp/$name.lcmlog
}

cell clean lockstep 1.5
cell drop5 lockstep 1.5 --inject-drop 0.05
cell duplicate5 lockstep 1.5 --inject-duplicate 0.05
cell reorder5 lockstep 1.5 --inject-reorder 0.05
cell delay1 lockstep 1.5 --inject-delay-ticks 1
cell nan lockstep 1.5 --inject-nan-at 1.0 --inject-nan-ticks 5
cell payload_step lockstep 1.5 --inject-payload-step-at 1.0 --inject-payload-step-kg 0.294
cell bus_off realtime 1.5 --inject-bus-off-at 0.8 --inject-bus-off-ms 100
echo MATRIX-DONE
