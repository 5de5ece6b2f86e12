# HIL payload (inside the VM, busybox sh, cwd /hil): the fault matrix of
# over a real vcan0 (CAN FD frames of rcs.dbc) for one robot. The
# cells are /hil/cells.sh, written by tests/hil/test_hil_fault_matrix.py from
# tests/integration/fault_cells.py: FW_ARGS and SIM_ARGS (the robot's
# controller run, as over LCM), then one line "cell NAME CLOCK DURATION
# SIM-INJECT-ARGS..." per cell. rcs-sim injects each fault on the state
# frames it sends (--inject-*), rcs-fw runs over CAN, everything else is on
# LCM on the VM's loopback, recorded by rcs-logger. Per cell NAME the log and
# both programs' stderr come back between LOG-NAME-BEGIN/END, FW-NAME-..,
# SIM-NAME-.. (gzip + base64) and the exit codes as "rc NAME fw=.. sim=..".
# All cells run lockstep: under TCG the VM cannot keep a 1 kHz loop
# (measured: 574-1,200 of 1,500 plant ticks overran), and the link's loss
# over CAN is a bus-off, which the firmware faults on at the next tick
# without a clock of its own.
set -e
cd /hil
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
echo 4194304 > /proc/sys/net/core/rmem_max

cell() {   # NAME CLOCK DURATION SIM-INJECT-ARGS...
    name=$1; clock=$2; dur=$3; shift 3
    rm -f /tmp/$name.lcmlog
    bin/rcs-logger --quiet /tmp/$name.lcmlog &
    LG=$!
    until [ -e /tmp/$name.lcmlog ] || ! kill -0 $LG 2>/dev/null; do sleep 0.02; done   # rcs-logger creates its file once it listens
    # rcs-sim starts its plant when it hears the firmware's CTRL_CONFIG
    bin/rcs-fw $FW_ARGS --clock $clock --duration $dur 2> /tmp/fw_$name.txt &
    FW=$!
    src=0; bin/rcs-sim $SIM_ARGS --clock $clock --duration $dur "$@" 2> /tmp/sim_$name.txt || src=$?
    frc=0; wait $FW || frc=$?
    sleep 0.05   # the last datagrams through the loopback; the logger drains its socket on SIGINT
    kill -INT $LG; wait $LG || true
    echo "rc $name fw=$frc sim=$src"
    hil-block LOG-$name /tmp/$name.lcmlog; hil-block FW-$name /tmp/fw_$name.txt; hil-block SIM-$name /tmp/sim_$name.txt
    rm -f /tmp/$name.lcmlog
}

. /hil/cells.sh
echo MATRIX-DONE
