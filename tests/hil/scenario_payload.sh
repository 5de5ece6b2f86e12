# HIL payload (runs inside the VM, busybox sh, cwd /hil): one scenario over a
# real vcan0, as `rcs-run --vm` asks. /hil/scenario.sh, written on the host
# from the scenario file (host/tools/scenarios.py), defines the shell
# functions fw and sim: rcs-fw and rcs-sim with all of the scenario's options
# and the transport. Everything else is on LCM on the VM's loopback, recorded
# by rcs-logger; the log comes back gzip+base64 between LOG-BEGIN and LOG-END,
# both programs' stderr between FW-BEGIN/END and SIM-BEGIN/END, and (when
# bin/candump is there) `candump -L vcan0` of the bus between CANDUMP-BEGIN/END.
set -e
cd /hil
. /hil/scenario.sh
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
# the logger keeps every message only if the kernel grants its receive buffer
echo 4194304 > /proc/sys/net/core/rmem_max
rm -f /tmp/run.lcmlog
bin/rcs-logger --quiet /tmp/run.lcmlog &
LG=$!
if [ -x bin/candump ]; then bin/candump -L vcan0 > /tmp/can.log & CD=$!; sleep 0.2; fi
until [ -e /tmp/run.lcmlog ] || ! kill -0 $LG 2>/dev/null; do sleep 0.02; done   # rcs-logger creates its file once it listens
# rcs-sim starts its plant when it hears the firmware's CTRL_CONFIG
fw 2> /tmp/fw.txt &
FW=$!
src=0; sim 2> /tmp/sim.txt || src=$?
frc=0; wait $FW || frc=$?
echo fw_rc=$frc; echo sim_rc=$src
sleep 0.05   # the last datagrams through the loopback; the logger drains its socket on SIGINT
kill -INT $LG; wait $LG || true
hil-block LOG /tmp/run.lcmlog; hil-block FW /tmp/fw.txt; hil-block SIM /tmp/sim.txt
if [ -n "${CD:-}" ]; then kill $CD; wait $CD || true; hil-block CANDUMP /tmp/can.log; fi
