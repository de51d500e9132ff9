#!/usr/bin/env bash
# Installs, builds, and runs the main job on bundled data: the real thing over loopback.
# `easyreg serve` with the bundled lumbar spine (BSD-3-Clause, data/LICENSES) as the model, and
# a simulated HoloLens 2 (`easyreg simulate --connect`: the real AHAT unit-ray table, the
# sensor model, the anatomy moving up to 100 mm/s and 30 deg/s, the head moving too) that
# marks the region, traces tool points for the depth correction, streams 10 s of 45 Hz AHAT
# frames and scores every POSE it gets back against ground truth. Outputs go to ./out/, with a
# picture of what the server saw at each registration and state change in out/snapshots/
# (docs/visual-check.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
easyreg=./build/apps/easyreg
mkdir -p out
"$easyreg" prepare data/spine_lumbar_L1-L5_vhm.ply -o out/spine_model.ply --points 5000

# The server on a free loopback port, recording the session and writing snapshots (the demo's own
# recording in out/: a re-run replaces it, so --overwrite).
rm -rf out/snapshots
"$easyreg" serve --model out/spine_model.ply --port 0 --record out/served_session.ereg --overwrite --snapshots out/snapshots > out/serve.log 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null || true' EXIT
port=""
for _ in $(seq 1 200); do
  port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' out/serve.log | head -n 1)
  [[ -n "$port" ]] && break
  kill -0 "$server" 2>/dev/null || { cat out/serve.log; exit 1; }
  sleep 0.1
done
[[ -n "$port" ]] || { echo "the server did not start"; cat out/serve.log; exit 1; }

"$easyreg" simulate --model data/spine_lumbar_L1-L5_vhm.ply --scenario data/scenarios/moving.json \
  --connect "127.0.0.1:$port" --json out/session_report.json
kill -INT "$server"
wait "$server"
trap - EXIT
echo "--- server log (out/serve.log) ---"
cat out/serve.log
"$easyreg" inspect out/served_session.ereg
echo "--- snapshots (out/snapshots/, docs/visual-check.md) ---"
ls out/snapshots
