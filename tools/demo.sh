#!/usr/bin/env bash
# README command 1: install dependencies, build, start binpickd on data/binpick.db (migrated), seed the demo part,
# gripper and conveyor cell (with the seed's homography) through the real CLI, and pick the parts in a synthetic
# conveyor image; then a 3D bin cell (sensor-to-world calibration from the renderer's sensor pose) and a pick on a
# synthetic depth image of a bin of the same part, with the 3D debug picture. binpickd keeps running for grpcurl
# and further calls, with its read-only web console (the cell pages of both demo cells, /metrics) on
# BINPICK_HTTP_LISTEN (docs/operations-web.md).
#   --tls: the same over TLS with mutual TLS: a throw-away CA made at run time (openssl) signs binpickd's
#   certificate (for 127.0.0.1 and localhost) and a client certificate; binpickd serves --tls-cert/--tls-key and
#   requires client certificates (--tls-client-ca); every binpick call and a short binpick-cell run of the demo-bin
#   cell (3 parts, simulated robot) connect with them (data/tls/, data/demo-bin-cell-tls.json).
#   BINPICK_LISTEN (default 127.0.0.1:50051; port 0 = any free port), BINPICK_ADMIN_TOKEN (default: generated into data/admin-token),
#   BINPICK_HTTP_LISTEN (default 127.0.0.1:8080; port 0 = any free port),
#   BINPICK_DEMO_NO_BUILD=1 skips install-deps and the build (build/bin/ must be built: for tests).
set -euo pipefail
cd "$(dirname "$0")/.."
TLS=0
for arg in "$@"; do
  case "$arg" in
    --tls) TLS=1 ;;
    *) echo "usage: bash tools/demo.sh [--tls]" >&2; exit 2 ;;
  esac
done

if [ "${BINPICK_DEMO_NO_BUILD:-0}" != 1 ]; then
  bash docker/install-deps.sh
  cmake --preset release >/dev/null
  cmake --build --preset release
fi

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
BINPICK=("$BIN/binpick")
SERVER_TLS=()
if [ "$TLS" = 1 ]; then
  # A CA made here, for this demo only (kept in data/tls/, private keys mode 600), signing the server's and one
  # client's certificate; EC P-256, valid 30 days.
  mkdir -p data/tls
  (
    cd data/tls && umask 077
    ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
    openssl req -x509 "${ec[@]}" -keyout ca.key -out ca.pem -days 30 -subj "/CN=binpick demo CA" 2>/dev/null
    printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\n' > server.ext
    openssl req "${ec[@]}" -keyout server.key -out server.csr -subj "/CN=localhost" 2>/dev/null
    openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 30 \
      -extfile server.ext 2>/dev/null
    openssl req "${ec[@]}" -keyout client.key -out client.csr -subj "/CN=demo cell" 2>/dev/null
    openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 30 2>/dev/null
  )
  SERVER_TLS=(--tls-cert data/tls/server.pem --tls-key data/tls/server.key --tls-client-ca data/tls/ca.pem)
  BINPICK+=(--tls --ca-cert data/tls/ca.pem --client-cert data/tls/client.pem --client-key data/tls/client.key)
  echo "demo: TLS with client certificates (mTLS), CA made for this run: data/tls/ca.pem"
fi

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
  --record-picks-per-cell 20 "${SERVER_TLS[@]}" > data/binpickd.log 2>&1 &
echo $! > data/binpickd.pid
for _ in $(seq 100); do [ -s data/binpickd.port ] && [ -s data/binpickd.http-port ] && break; sleep 0.1; done
if [ ! -s data/binpickd.port ] || [ ! -s data/binpickd.http-port ]; then
  echo "demo: binpickd did not start:"; cat data/binpickd.log; exit 1
fi
if [[ "$LISTEN" == *:0 ]]; then  # any free port (tests): the one binpickd took
  LISTEN="${LISTEN%:0}:$(cat data/binpickd.port)"
  export BINPICK_SERVER="$LISTEN"
fi
CONSOLE="http://${HTTP_LISTEN%:*}:$(cat data/binpickd.http-port)/"
echo "demo: binpickd serving on $LISTEN (pid $(cat data/binpickd.pid), log data/binpickd.log, db data/binpick.db)"
echo "demo: web console on $CONSOLE (log in with the admin token in data/admin-token)"

# Seed the catalog once (idempotent).
"${BINPICK[@]}" parts get demo-l-joint >/dev/null 2>&1 || "${BINPICK[@]}" parts create --id demo-l-joint \
  --display-name "L pipe joint (seed 001)" --mesh data/demo/l_pipe_joint.obj --units mm \
  --grasps data/demo/l_pipe_joint.grasps.json >/dev/null
"${BINPICK[@]}" grippers get demo-parallel >/dev/null 2>&1 || "${BINPICK[@]}" grippers create --id demo-parallel \
  --display-name "Parallel gripper 40 mm" --mesh data/demo/parallel_gripper.obj --units mm --kind parallel \
  --spec data/demo/parallel_gripper.spec.json >/dev/null
"${BINPICK[@]}" grippers get demo-vacuum >/dev/null 2>&1 || "${BINPICK[@]}" grippers create --id demo-vacuum \
  --display-name "Suction cup 16 mm" --mesh data/demo/vacuum_gripper.obj --units mm --kind vacuum \
  --spec data/demo/vacuum_gripper.spec.json >/dev/null

"${BINPICK[@]}" cells get demo-belt >/dev/null 2>&1 || "${BINPICK[@]}" cells create --id demo-belt \
  --display-name "Conveyor cell (seed 001)" --default-part demo-l-joint --default-gripper demo-parallel \
  --spec data/demo/belt_cell.json >/dev/null
"${BINPICK[@]}" calibrations get seed --cell demo-belt >/dev/null 2>&1 || "${BINPICK[@]}" calibrate homography \
  --cell demo-belt --id seed --pairs data/demo/seed_table3_pairs.csv --note "seed 001 Table III"

echo "demo: catalog"
"${BINPICK[@]}" parts list
"${BINPICK[@]}" grippers list
"${BINPICK[@]}" cells list

echo "demo: a synthetic conveyor image at night with one lamp (3 L-joints apart and a pair lying against each other), picked through binpickd"
"$BIN/binpick-synth" conveyor --shape l_pipe_joint --lamps 1 --time night --parts 3 --touching-pairs 1 --seed 7 \
  --out data/demo-belt.png > data/demo-belt.truth.json
"${BINPICK[@]}" pick --cell demo-belt --image data/demo-belt.png --debug-png data/demo-pick.png
echo "demo: ground truth of that image: data/demo-belt.truth.json; JSON reply: add --json"

echo "demo: a synthetic bin of 8 L-joints as a 16-bit depth image, picked in 3D through binpickd"
"$BIN/binpick-synth" bin --mesh data/demo/l_pipe_joint.obj --units mm --instances 8 --seed 7 \
  --out data/demo-bin.png > data/demo-bin.truth.json
"${BINPICK[@]}" cells get demo-bin >/dev/null 2>&1 || "${BINPICK[@]}" cells create --id demo-bin \
  --display-name "Bin cell (seed 000)" --default-part demo-l-joint --default-gripper demo-parallel \
  --spec data/demo/bin_cell.json >/dev/null
# The sensor pose the renderer used (data/demo-bin.json, beside the depth PNG) becomes the cell's active
# SENSOR_TO_WORLD calibration, as a taught pattern would give it.
/usr/bin/python3 -c 'import json,sys; k=json.load(open(sys.argv[1])); json.dump({"kind":"sensor_to_world","active":True,"X_WS":k["X_WS"],"note":"demo: pose of the synthetic sensor"}, open(sys.argv[2],"w"))' \
  data/demo-bin.json data/demo-bin.calibration.json
"${BINPICK[@]}" calibrations get s2w --cell demo-bin >/dev/null 2>&1 || "${BINPICK[@]}" calibrations create \
  --cell demo-bin --id s2w --spec data/demo-bin.calibration.json >/dev/null
"${BINPICK[@]}" pick --cell demo-bin --depth data/demo-bin.png --intrinsics data/demo-bin.json \
  --debug-png data/demo-pick-3d.png
echo "demo: ground truth of that bin: data/demo-bin.truth.json"
if [ "$TLS" = 1 ]; then
  # The demo-bin cell's loop (bin_cell_loop.json: simulated robot, synthetic bin) over mTLS, 3 parts.
  (umask 077; printf '%s\n' "$BINPICK_ADMIN_TOKEN" > data/tls/token)
  /usr/bin/python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); c.update(server=sys.argv[2], token_file="tls/token", tls=True, ca_cert="tls/ca.pem", client_cert="tls/client.pem", client_key="tls/client.key", max_cycles=20); c["sensor"].update(mesh="demo/l_pipe_joint.obj", parts=3); json.dump(c, open(sys.argv[3], "w"), indent=2)' \
    data/demo/bin_cell_loop.json "$LISTEN" data/demo-bin-cell-tls.json
  echo "demo: binpick-cell over mTLS on demo-bin (3 parts, simulated robot): data/demo-bin-cell-tls.json"
  "$BIN/binpick-cell" --config data/demo-bin-cell-tls.json > data/demo-bin-cell-tls.log 2>&1 || {
    echo "demo: binpick-cell failed:"; tail -20 data/demo-bin-cell-tls.log; exit 1; }
  tail -1 data/demo-bin-cell-tls.log
fi
echo "demo: both picks are on the cell pages: open $CONSOLE and log in with the token in data/admin-token"
echo "demo:   (or open ${CONSOLE}?token=\$(cat data/admin-token) once: it sets a cookie and drops the token from the address)"
echo "demo: binpickd keeps running; stop it with: kill \$(cat data/binpickd.pid)"
