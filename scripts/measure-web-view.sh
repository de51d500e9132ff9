#!/usr/bin/env bash
# What the live web view costs tracking: `serve --ui-port` and `simulate --connect` on
# moving.json (450 frames), without a page and with the page open in headless Chromium, RUNS
# times each, alternating; prints the session report's latency per run (docs/benchmarks.md,
# "The web view"). Needs a build (scripts/build.sh) and chromium, chromium-driver, python3-selenium.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
easyreg=./build/apps/easyreg
model=data/spine_lumbar_L1-L5_vhm.ply
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
one_run() {  # $1: 1 with the page open
  local port ui server page=""
  port=$(free_port); ui=$(free_port)
  "$easyreg" serve --model "$model" --port "$port" --ui-port "$ui" > "$out/serve.log" 2>&1 &
  server=$!
  until curl -sf "http://127.0.0.1:$ui/api/info" > /dev/null; do sleep 0.2; done
  if [[ "$1" == 1 ]]; then /usr/bin/python3 scripts/open-web-view.py "http://127.0.0.1:$ui/" 28 > "$out/page.log" 2>&1 & page=$!; sleep 3; fi
  "$easyreg" simulate --model "$model" --scenario data/scenarios/moving.json --connect "127.0.0.1:$port" --json "$out/r.json" > /dev/null 2>&1
  [[ -n "$page" ]] && wait "$page"
  kill -INT "$server"; wait "$server" || true
  /usr/bin/python3 - "$1" "$out/r.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[2])); t = r["tracking"]
print(f"page {'open' if sys.argv[1] == '1' else 'none'}: latency median {t['latency_ms']['median']:.2f} ms, p99 "
      f"{t['latency_ms']['p99']:.2f} ms, {r['frames']['processed']}/{r['frames']['sent']} frames, "
      f"error median {t['translation_error_mm']['median']:.3f} mm")
PY
}
for _ in $(seq 1 "$runs"); do one_run 0; one_run 1; done
