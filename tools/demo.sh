#!/usr/bin/env bash
# README command 1: install dependencies, build, start binpickd on data/binpick.db (migrated), seed the demo part,
# gripper and conveyor cell (with the seed's homography) through the real CLI, and pick the parts in a synthetic
# conveyor image; then a 3D bin cell (sensor-to-world calibration from the renderer's sensor pose) and a pick on a
# synthetic depth image of a bin of the same part, with the 3D debug picture. binpickd keeps running for grpcurl
# and further calls.
# and further calls, with its read-only web console (the cell pages of both demo cells, /metrics) on
# BINPICK_HTTP_LISTEN (docs/operations-web.md).
#   BINPICK_LISTEN (default 127.0.0.1:50051), BINPICK_ADMIN_TOKEN (default: generated into data/admin-token),
#   BINPICK_HTTP_LISTEN (default 127.0.0.1:8080)
set -euo pipefail
cd "$(dirname "$0")/.."

bash docker/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release

mkdir -p data
LISTEN="${BINPICK_LISTEN:-127.0.0.1:50051}"
HTTP_LISTEN="${BINPICK_HTTP_LISTEN:-127.0.0.1:8080}"
if [ -z "${BINPICK_ADMIN_TOKEN:-}" ]; then
  if [ ! -s data/admin-token ]; then
    (umask 077; head -c 24 /dev/urandom | base64 | tr '+/' '-_' > data/admin-token)
  fi
  BINPICK_ADMIN_TOKEN="$(cat data/admin-token)"
fi
export BINPICK_SERVER="$LISTEN" BINPICK_TOKEN="$BINPICK_ADMIN_TOKEN"
BIN=build/bin

if [ -s data/binpickd.pid ] && kill -0 "$(cat data/binpickd.pid)" 2>/dev/null; then
  echo "demo: binpickd already running (pid $(cat data/binpickd.pid)); restarting it on the new build"
  old_pid="$(cat data/binpickd.pid)"; kill "$old_pid"
  # It drains and releases its ports: wait until it is gone (at most ~30 s).
  for _ in $(seq 300); do kill -0 "$old_pid" 2>/dev/null || break; sleep 0.1; done
fi
rm -f data/binpickd.port data/binpickd.http-port
# The web console keeps the last 20 picks of each cell (with their debug pictures) for the cell pages.
nohup "$BIN/binpickd" --listen "$LISTEN" --db data/binpick.db --admin-token "$BINPICK_ADMIN_TOKEN" \
  --port-file data/binpickd.port --http-listen "$HTTP_LISTEN" --http-port-file data/binpickd.http-port \
  --record-picks-per-cell 20 > data/binpickd.log 2>&1 &
echo $! > data/binpickd.pid
for _ in $(seq 100); do [ -s data/binpickd.port ] && [ -s data/binpickd.http-port ] && break; sleep 0.1; done
if [ ! -s data/binpickd.port ] || [ ! -s data/binpickd.http-port ]; then
  echo "demo: binpickd did not start:"; cat data/binpickd.log; exit 1
fi
CONSOLE="http://${HTTP_LISTEN%:*}:$(cat data/binpickd.http-port)/"
echo "demo: binpickd serving on $LISTEN (pid $(cat data/binpickd.pid), log data/binpickd.log, db data/binpick.db)"
echo "demo: web console on $CONSOLE (log in with the admin token in data/admin-token)"

# Seed the catalog once (idempotent).
"$BIN/binpick" parts get demo-l-joint >/dev/null 2>&1 || "$BIN/binpick" parts create --id demo-l-joint \
  --display-name "L pipe joint (seed 001)" --mesh data/demo/l_pipe_joint.obj --units mm \
  --grasps data/demo/l_pipe_joint.grasps.json >/dev/null
"$BIN/binpick" grippers get demo-parallel >/dev/null 2>&1 || "$BIN/binpick" grippers create --id demo-parallel \
  --display-name "Parallel gripper 40 mm" --mesh data/demo/parallel_gripper.obj --units mm --kind parallel \
  --spec data/demo/parallel_gripper.spec.json >/dev/null
"$BIN/binpick" grippers get demo-vacuum >/dev/null 2>&1 || "$BIN/binpick" grippers create --id demo-vacuum \
  --display-name "Suction cup 16 mm" --mesh data/demo/vacuum_gripper.obj --units mm --kind vacuum \
  --spec data/demo/vacuum_gripper.spec.json >/dev/null

"$BIN/binpick" cells get demo-belt >/dev/null 2>&1 || "$BIN/binpick" cells create --id demo-belt \
  --display-name "Conveyor cell (seed 001)" --default-part demo-l-joint --default-gripper demo-parallel \
  --spec data/demo/belt_cell.json >/dev/null
"$BIN/binpick" calibrations get seed --cell demo-belt >/dev/null 2>&1 || "$BIN/binpick" calibrate homography \
  --cell demo-belt --id seed --pairs data/demo/seed_table3_pairs.csv --note "seed 001 Table III"

echo "demo: catalog"
"$BIN/binpick" parts list
"$BIN/binpick" grippers list
"$BIN/binpick" cells list

echo "demo: a synthetic conveyor image at night with one lamp (3 L-joints), picked through binpickd"
"$BIN/binpick-synth" conveyor --shape l_pipe_joint --lamps 1 --time night --parts 3 --seed 7 \
  --out data/demo-belt.png > data/demo-belt.truth.json
"$BIN/binpick" pick --cell demo-belt --image data/demo-belt.png --debug-png data/demo-pick.png
echo "demo: ground truth of that image: data/demo-belt.truth.json; JSON reply: add --json"

echo "demo: a synthetic bin of 8 L-joints as a 16-bit depth image, picked in 3D through binpickd"
"$BIN/binpick-synth" bin --mesh data/demo/l_pipe_joint.obj --units mm --instances 8 --seed 7 \
  --out data/demo-bin.png > data/demo-bin.truth.json
"$BIN/binpick" cells get demo-bin >/dev/null 2>&1 || "$BIN/binpick" cells create --id demo-bin \
  --display-name "Bin cell (seed 000)" --default-part demo-l-joint --default-gripper demo-parallel \
  --spec data/demo/bin_cell.json >/dev/null
# The sensor pose the renderer used (data/demo-bin.json, beside the depth PNG) becomes the cell's active
# SENSOR_TO_WORLD calibration, as a taught pattern would give it.
/usr/bin/python3 -c 'import json,sys; k=json.load(open(sys.argv[1])); json.dump({"kind":"sensor_to_world","active":True,"X_WS":k["X_WS"],"note":"demo: pose of the synthetic sensor"}, open(sys.argv[2],"w"))' \
  data/demo-bin.json data/demo-bin.calibration.json
"$BIN/binpick" calibrations get s2w --cell demo-bin >/dev/null 2>&1 || "$BIN/binpick" calibrations create \
  --cell demo-bin --id s2w --spec data/demo-bin.calibration.json >/dev/null
"$BIN/binpick" pick --cell demo-bin --depth data/demo-bin.png --intrinsics data/demo-bin.json \
  --debug-png data/demo-pick-3d.png
echo "demo: ground truth of that bin: data/demo-bin.truth.json"
echo "demo: both picks are on the cell pages: open $CONSOLE and log in with the token in data/admin-token"
echo "demo:   (or open ${CONSOLE}?token=\$(cat data/admin-token) once: it sets a cookie and drops the token from the address)"
echo "demo: binpickd keeps running; stop it with: kill \$(cat data/binpickd.pid)"
