#!/usr/bin/env bash
# The demo on the reference rig (issue 8 grows this into the full live run).
set -euo pipefail
cd "$(dirname "$0")/.."
for b in contactd contactd-sim contactd-replay contactd-monitor; do
  [ -x build/bin/$b ] || { echo "demo: build/bin/$b is not built yet; the demo needs the daemon, simulator, replayer and monitor"; exit 0; }
done
echo "demo: all parts present, but the demo script itself is not written yet"
