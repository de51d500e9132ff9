#!/usr/bin/env bash
# What the live web view costs tracking: `easyreg bench session --runs RUNS` (moving.json, the
# served path in one process), once without a page and once with `--ui-port` and the page open
# in headless Chromium for the whole run (docs/benchmarks.md, "The web view"). Needs a build
# (scripts/build.sh) and chromium, chromium-driver, python3-selenium.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
easyreg=./build/apps/easyreg
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ui=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
echo "--- without a page ---"
"$easyreg" bench session --runs "$runs" --json "$out/none.json"
echo "--- with the page open ---"
"$easyreg" bench session --runs "$runs" --ui-port "$ui" --json "$out/page.json" > "$out/page.txt" &
bench=$!
until curl -sf "http://127.0.0.1:$ui/api/info" > /dev/null; do sleep 0.2; done
/usr/bin/python3 scripts/open-web-view.py "http://127.0.0.1:$ui/" 600 > "$out/browser.txt" 2>&1 &
browser=$!
wait "$bench"
wait "$browser"  # it closes the browser once the server has gone
cat "$out/page.txt" "$out/browser.txt"
