# HIL payload (runs inside the VM, busybox sh, cwd /hil): an identification run, the
# training excitation of arm2 against the payload and friction of make ident-record, over vcan0 (CAN FD
# frames of rcs.dbc), everything else on LCM on the VM's loopback, recorded by
# rcs-logger; the log comes back gzip+base64 between LOG-BEGIN and LOG-END, and
# (when bin/candump is there) `candump -L vcan0` of the bus between CANDUMP-BEGIN/END.
set -e
cd /hil
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
# the logger keeps every message only if the kernel grants its receive buffer
echo 4194304 > /proc/sys/net/core/rmem_max
bin/rcs-logger --quiet /tmp/run.lcmlog &
LG=$!
if [ -x bin/candump ]; then bin/candump -L vcan0 > /tmp/can.log & CD=$!; fi
sleep 0.5
bin/rcs-fw --robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --controller smc_pi_sat --C 5,5 --phi 0.5,0.5 --ki 75,75 --trajectory fourier --excitation host/robots/arm2_excitation.exc --cycles 1 --duration 10 --quiet &
FW=$!
sleep 0.5
bin/rcs-sim --robot host/robots/arm2.robot --transport can --iface vcan0 --can fd --dbc rcs.dbc --payload-mass 0.147 --payload-inertia 0.0005 --viscous 0.005,0.003 --coulomb 0.02,0.01 --q0 -1.031842768165417,1.0522582288912465 --duration 10 --quiet
wait $FW; echo fw_rc=$?
sleep 0.5
kill -INT $LG; wait $LG || true
echo LOG-BEGIN; gzip -c /tmp/run.lcmlog | base64; echo LOG-END
if [ -n "${CD:-}" ]; then kill $CD; wait $CD || true; echo CANDUMP-BEGIN; gzip -c /tmp/can.log | base64; echo CANDUMP-END; fi
