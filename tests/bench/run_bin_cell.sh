#!/bin/bash
# One simulated bin-cell run (20 L-joints) on a binpickd of its own (free loopback port, fresh database, the
# tools/demo.sh catalog and demo-bin cell with the synthetic sensor pose as its calibration), by hand:
#   bash tests/bench/run_bin_cell.sh GRIPPER(parallel|vacuum) SEED MAX_SHAKES [PHYSICAL 1 (default) | 0] [OUT_DIR]
# PHYSICAL 1 sets "sensor.gripper" (the physical grasp rule). Prints the run's last lines; everything in OUT_DIR.
set -e
WT="$(cd "$(dirname "$0")/../.." && pwd)"; BIN=$WT/build/bin
D="${5:-/tmp/binpick-cell-run/$1_$2_$3_${4:-1}}"; rm -rf "$D"; mkdir -p "$D"; cd "$D"
TOKEN=run$$-$RANDOM; echo $TOKEN > token
$BIN/binpickd --listen 127.0.0.1:0 --db $D/db.sqlite --admin-token $TOKEN --port-file $D/port > $D/binpickd.log 2>&1 &
PID=$!; trap "kill $PID" EXIT
for _ in $(seq 100); do [ -s $D/port ] && break; sleep 0.1; done
export BINPICK_SERVER=127.0.0.1:$(cat $D/port) BINPICK_TOKEN=$TOKEN
DEMO=$WT/data/demo
$BIN/binpick parts create --id demo-l-joint --mesh $DEMO/l_pipe_joint.obj --units mm --grasps $DEMO/l_pipe_joint.grasps.json >/dev/null
$BIN/binpick grippers create --id demo-parallel --mesh $DEMO/parallel_gripper.obj --units mm --kind parallel --spec $DEMO/parallel_gripper.spec.json >/dev/null
$BIN/binpick grippers create --id demo-vacuum --mesh $DEMO/vacuum_gripper.obj --units mm --kind vacuum --spec $DEMO/vacuum_gripper.spec.json >/dev/null
$BIN/binpick cells create --id demo-bin --default-part demo-l-joint --default-gripper demo-parallel --spec $DEMO/bin_cell.json >/dev/null
$BIN/binpick-synth bin --mesh $DEMO/l_pipe_joint.obj --units mm --instances 1 --seed 1 --out $D/s.png > /dev/null
python3 -c 'import json,sys; k=json.load(open(sys.argv[1])); json.dump({"kind":"sensor_to_world","active":True,"X_WS":k["X_WS"]}, open(sys.argv[2],"w"))' $D/s.json $D/cal.json
$BIN/binpick calibrations create --cell demo-bin --id s2w --spec $D/cal.json >/dev/null
python3 - "$1" "$2" "$3" "${4:-1}" "$BINPICK_SERVER" "$TOKEN" "$DEMO" <<'PY'
import json,sys
g,seed,shakes,phys,server,token,demo=sys.argv[1:]
c={"server":server,"token":token,"cell":"cells/demo-bin","part":"parts/demo-l-joint","gripper":"grippers/demo-"+g,
   "place_X_WT":{"position_m":[0.45,0.0,0.10],"quaternion_wxyz":[0,1,0,0]},"picks_per_scan":1,"max_cycles":80,
   "max_empty_scans":2,"max_shakes":int(shakes),"max_failed_grasps_in_a_row":3,"rpc_timeout_s":30,
   "sensor":{"kind":"synthetic_bin","mesh":demo+"/l_pipe_joint.obj","units":"mm","parts":20,"seed":int(seed),"grasp_tolerance_m":0.005},
   "robot":{"kind":"simulated"}}
if phys=="1": c["sensor"]["gripper"]={"kind":g}
json.dump(c,open("cell.json","w"),indent=1)
PY
$BIN/binpick-cell --config cell.json > cell.log 2>&1 || true
tail -4 cell.log
