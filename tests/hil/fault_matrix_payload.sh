# HIL payload (inside the VM, busybox sh, cwd /hil): the fault matrix of every
# robot over real vcan links (CAN FD frames of rcs.dbc), in two lanes that run
# side by side: lane N has its own vcanN and its own LCM port, so its cells
# never hear the other lane's. A lockstep cell is a ping-pong of three
# processes that keeps about 1.3 of the 2 vCPUs busy; two lanes fill them.
# The lanes are /hil/lane0.sh and /hil/lane1.sh, written by
# tests/hil/test_hil_fault_matrix.py from tests/integration/fault_cells.py:
# one line "cell NAME CLOCK DURATION 'RCS-FW ARGS' 'RCS-SIM ARGS'" per cell
# (rcs-sim injects the cell's fault on the state frames it sends, rcs-fw runs
# over CAN, everything else is on LCM on the VM's loopback, recorded by
# rcs-logger). A lane's output is kept in a file and printed when both are
# done: per cell NAME the log and both programs' stderr between
# LOG-NAME-BEGIN/END, FW-NAME-.., SIM-NAME-.. (gzip + base64) and the exit
# codes as "rc NAME fw=.. sim=..".
# All cells run lockstep: under TCG the VM cannot keep a 1 kHz loop
# (measured: 574-1,200 of 1,500 plant ticks overran), and the link's loss
# over CAN is a bus-off, which the firmware faults on at the next tick
# without a clock of its own.
set -e
cd /hil
echo 4194304 > /proc/sys/net/core/rmem_max
ip link add dev vcan1 type vcan 2>/dev/null || /sbin/ip.iproute2 link add dev vcan1 type vcan
ip link set up vcan1
block() { echo "$1-BEGIN"; gzip -c "$2" | base64; echo "$1-END"; }

cell() {   # NAME CLOCK DURATION FW-ARGS SIM-ARGS (in a lane: $IFACE, $LCM_DEFAULT_URL)
    name=$1; clock=$2; dur=$3; fw=$(echo "$4" | sed "s/vcan0/$IFACE/"); sim=$(echo "$5" | sed "s/vcan0/$IFACE/")
    bin/rcs-logger --quiet /tmp/$name.lcmlog &
    LG=$!
    sleep 0.3
    bin/rcs-fw $fw --clock $clock --duration $dur 2> /tmp/fw_$name.txt &
    FW=$!
    sleep 0.3
    src=0; bin/rcs-sim $sim --clock $clock --duration $dur 2> /tmp/sim_$name.txt || src=$?
    frc=0; wait $FW || frc=$?
    sleep 0.3
    kill -INT $LG; wait $LG || true
    echo "rc $name fw=$frc sim=$src"
    block LOG-$name /tmp/$name.lcmlog; block FW-$name /tmp/fw_$name.txt; block SIM-$name /tmp/sim_$name.txt
    rm -f /tmp/$name.lcmlog
}

lane() {   # N: cells of /hil/laneN.sh on vcanN and LCM port 7667+N
    IFACE=vcan$1
    LCM_DEFAULT_URL="udpm://239.255.76.67:$((7667 + $1))?ttl=0&recv_buf_size=4194304"
    export LCM_DEFAULT_URL
    . /hil/lane$1.sh
    echo "LANE-$1-DONE"
}

lane 0 > /tmp/lane0.out 2>&1 &
L0=$!
lane 1 > /tmp/lane1.out 2>&1 || true
wait $L0 || true
cat /tmp/lane0.out /tmp/lane1.out
grep -q LANE-0-DONE /tmp/lane0.out && grep -q LANE-1-DONE /tmp/lane1.out && echo MATRIX-DONE
