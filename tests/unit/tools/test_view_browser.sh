#!/usr/bin/env bash
# contactd-view in headless chromium (tests/unit/tools/check_view.py), in a
# private network namespace holding only loopback: the page must load and
# draw with no network at all. Screenshots under build/view-test/.
set -u
cd "$(dirname "$0")/../../.." || exit 1
if [ -z "${CDT_NETNS:-}" ]; then
  # (root: a plain network namespace; otherwise one inside a user namespace)
  ns=(-n); [ "$(id -u)" -eq 0 ] || ns=(-r -n)
  exec unshare "${ns[@]}" env CDT_NETNS=1 LCM_DEFAULT_URL='udpm://239.255.76.67:7667?ttl=0' bash -c \
    'ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && exec "$0" "$@"' "$0" "$@"
fi
PY=build/tools/python3
for f in "$PY" build/bin/contactd build/bin/contactd-sim build/bin/contactd-view /usr/bin/chromium \
         build/view/node_modules/playwright-core; do
  [ -e "$f" ] || { echo "t_view_browser: $f is missing (run scripts/install-deps.sh and make)"; echo "view: 0 passed, 1 failed"; exit 1; }
done
command -v node >/dev/null || { echo "t_view_browser: node is missing (scripts/install-deps.sh)"; exit 1; }
exec "$PY" tests/unit/tools/check_view.py "$PY" "$LCM_DEFAULT_URL"
