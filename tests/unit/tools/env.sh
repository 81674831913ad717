# Sourced by tests/hil/t_tools_*.sh. Inside the CAN environment (tests/hil/run.sh)
# LCM_DEFAULT_URL is set and loopback multicast is routed; run by hand on a
# host, the test re-executes itself in a private network namespace of its own
# so no datagram leaves the machine.
cd "$(dirname "${BASH_SOURCE[0]}")/../../.." || exit 1
if [ -z "${LCM_DEFAULT_URL:-}" ] && [ -z "${CDT_NETNS:-}" ]; then
  exec unshare -n env CDT_NETNS=1 LCM_DEFAULT_URL='udpm://239.255.76.67:7667?ttl=0' bash -c \
    'ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && exec "$0" "$@"' "$0" "$@"
fi
URL=$LCM_DEFAULT_URL
case "$URL" in *ttl=0*) ;; *) echo "LCM URL must carry ttl=0, got '$URL'"; exit 1 ;; esac
PY=build/tools/python3
for f in "$PY" build/bin/contactd-monitor build/bin/contactd-supervisor-example; do
  [ -x "$f" ] || { echo "$f is not built (run make)"; exit 1; }
done
