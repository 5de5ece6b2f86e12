# HIL payload (runs inside the VM, busybox sh, cwd /hil): the SMC paper's
# Puma 560 tracking jtraj(qz, qr) with SMC-PI and an unknown 2 kg payload, firmware and simulator over a real vcan0 (CAN FD
# frames of rcs.dbc), everything else on LCM on the VM's loopback, recorded by
# rcs-logger; the log comes back gzip+base64 between LOG-BEGIN and LOG-END.
set -e
cd /hil
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
# the logger keeps every message only if the kernel grants its receive buffer
echo 4194304 > /proc/sys/net/core/rmem_max
bin/rcs-logger --quiet /tmp/run.lcmlog &
LG=$!
sleep 0.5
bin/rcs-fw --robot host/robots/puma560.robot --transport can --iface vcan0 --can fd --controller smc_pi_sat --C 10 --phi 0.05 --ki 20 --from-pose qz --to-pose qr --tf 2 --duration 3 --quiet &
FW=$!
sleep 0.5
bin/rcs-sim --robot host/robots/puma560.robot --transport can --iface vcan0 --can fd --dbc rcs.dbc --payload-mass 2 --start-pose qz --duration 3 --quiet
wait $FW; echo fw_rc=$?
sleep 0.5
kill -INT $LG; wait $LG || true
echo LOG-BEGIN; gzip -c /tmp/run.lcmlog | base64; echo LOG-END
