#!/usr/bin/env bash
# The service test's checks, run inside its bed: the user-mode kernel booted
# on a clean Debian 12 root with that root's systemd 252 as PID 1, vcan0..3
# up (tests/service/run.sh prepared everything in $CONTACTD_CANENV_DIR).
#
#  1. The package (when run.sh was given one): `apt install ./contactd_*.deb` offline from the root's
#     cache pulls the declared dependencies; the sysusers entry creates the
#     user; enabled and started, the service reads the buses and publishes;
#     `apt remove` leaves nothing but the conffiles, `apt purge` not them.
#  2. The unit as `make install PREFIX=/usr/local` ships it, set up as
#     docs/service.md tells a user: READY, SCHED_FIFO and locked memory under
#     its restrictions, CAN frames read, LCM at a subscriber outside the unit,
#     IPAddressDeny/Allow with a positive control, the watchdog restarting a
#     stalled loop, SIGHUP with a broken and a valid configuration, SIGTERM
#     within TimeoutStopSec, every journal line once.
#
# Times are read from the journal's monotonic stamps (log time), never judged
# against wall-clock windows; waits below only bound how long a step may hang.
set -u
D=$CONTACTD_CANENV_DIR
REPO=$(pwd)
export PATH=/usr/local/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin
export SYSTEMD_PAGER= SYSTEMD_COLORS=0
pass=0 fail=0
ok()  { pass=$((pass+1)); echo "service: ok: $1"; }
bad() { fail=$((fail+1)); echo "service: FAIL: $1"; }
jqe() { jq -e "$1" > /dev/null; }      # a JSON condition on stdin, quietly
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; return 1; fi; }
T0=$(date +%s.%N)
step() { awk -v a="$T0" -v b="$(date +%s.%N)" -v m="$1" 'BEGIN{printf "== [%.1f s] %s\n", b-a, m}'; }

# How long a start or restart may take before it counts as hung: the bed's
# kernel is a process of the host, and a loaded host stretches its start from
# seconds to tens of seconds (the bed's drop-in below gives the unit's
# TimeoutStartSec the same).
START_S=180
# Polls CMD... every 0.2 s for at most S seconds (a bound on hanging, not a judgement).
wait_for() { local s=$1; shift; local end=$(( $(date +%s) + s )); while ! "$@"; do
  [ "$(date +%s)" -ge $end ] && return 1; sleep 0.2; done; }

prop() { systemctl show -p "$2" --value "$1"; }
active() { [ "$(prop contactd ActiveState)" = active ] && [ "$(prop contactd SubState)" = running ]; }
mainpid() { prop contactd MainPID; }
# When a start fails: what systemd and the daemon said.
why() { systemctl status contactd 2>&1 | head -12 | sed 's/^/    /'; journalctl -u contactd -o cat | tail -25 | sed 's/^/    /'; }

# A mark in the journal and its monotonic stamp (µs).
mark() {
  logger -t contactd-test "$1"
  local t=""; local end=$(( $(date +%s) + 10 ))
  while [ -z "$t" ] && [ "$(date +%s)" -lt $end ]; do
    t=$(journalctl -t contactd-test -o json | jq -r --arg m "$1" 'select(.MESSAGE == $m) | .__MONOTONIC_TIMESTAMP' | tail -1)
    [ -n "$t" ] || sleep 0.1
  done
  echo "${t:-0}"
}
# The unit's journal after a stamp, as "stamp<TAB>message" (the daemon's own
# lines and systemd's about the unit).
jlines() {
  journalctl -u contactd.service -o json | jq -r --argjson t "$1" \
    'select((.__MONOTONIC_TIMESTAMP|tonumber) > $t) | "\(.__MONOTONIC_TIMESTAMP)\t\(.MESSAGE)"'
}
# The first stamp after $1 of a line matching the extended regex $2.
# (awk reads to the end: jq must not write into a closed pipe.)
jfirst() { jlines "$1" | awk -F'\t' -v re="$2" '!n && $2 ~ re {print $1; n=1}'; }
export -f jlines
ms() { awk -v a="$1" -v b="$2" 'BEGIN{printf "%.0f", (b-a)/1000}'; }

# One status through LCM, as JSON, from outside the unit (the monitor of the
# installation under test): prints it, fails when none came.
monitor() {
  local out; out=$(contactd-monitor --config /etc/contactd/contactd.yaml --json --once --timeout "${1:-10}" 2>/dev/null)
  [ -n "$out" ] && [ "$(jq -r '.received.status' <<<"$out")" != 0 ] && echo "$out"
}

# The configuration a user writes: the example, with what the bed lacks. Its
# loop wakes with millisecond jitter (timing is the host's), so sample ages
# up to 250 ms instead of the rig's 375 µs, and every 8th tick's residuals
# (LCM's system calls are slow there) — as the other HIL tests run. Its one
# CPU and slow system calls cannot carry an 8 kHz SCHED_FIFO loop: one that
# overruns would starve systemd itself (the HIL tests run without real-time
# scheduling instead); at 1 kHz, with the gain and filter cut-off that rate
# allows, the loop keeps SCHED_FIFO and leaves the CPU to the rest.
bed_config() {
  sed -e 's/max_age_us: 375/max_age_us: 250000/' -e 's/residual_decimation: 1 /residual_decimation: 8 /' \
      -e 's/^  rate_hz: 8000/  rate_hz: 1000/' -e 's/^  detect_gain: 1500/  detect_gain: 50/' \
      -e 's/velocity_filter: {type: butterworth2, cutoff_hz: 1000}/velocity_filter: {type: butterworth2, cutoff_hz: 200}/' \
    /etc/contactd/contactd.yaml.example > /etc/contactd/contactd.yaml
}

# Frames on the buses: the simulated rig's log, paced at 125 µs, in a loop.
replay_start() {
  "$1" "$D/scenario/can.log" vcan0=vcan0 vcan1=vcan1 vcan2=vcan2 vcan3=vcan3 --loops 1000 --quiet \
    > "$D/replay.out" 2>&1 &
  replay_pid=$!
}
replay_stop() { [ -n "${replay_pid:-}" ] && kill "$replay_pid" 2>/dev/null; wait "${replay_pid:-}" 2>/dev/null; replay_pid=; }

# The thread of the running service named contactd-rt: SCHED_FIFO?
rt_policy() { local p=$1 t; for t in /proc/$p/task/*; do
  [ "$(cat "$t/comm")" = contactd-rt ] && { chrt -p "${t##*/}" | sed -n 's/.*scheduling policy: //p'; return; }; done; }
vmlck_kb() { sed -n 's/^VmLck:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status"; }

# ---------------------------------------------------------------------------
# (run.sh --unit, the bed on the host's root, has no package to install.)
if ! ls "$D"/contactd_*.deb > /dev/null 2>&1; then
  step "the package: not run (no package given: make check-service runs it)"
else
step "the package"
deb=$(ls "$D"/contactd_*.deb)
cp "$deb" /root/
cd /root
apt_out=$(DEBIAN_FRONTEND=noninteractive apt install -y "./$(basename "$deb")" 2>&1); rc=$?
check "apt install ./$(basename "$deb") (the bed has no network: from the root's cache) succeeds" [ $rc -eq 0 ]
[ $rc -eq 0 ] || echo "$apt_out" | tail -20
pulled=$(grep -c '^Setting up ' <<<"$apt_out")
check "it pulled the package's dependencies ($((pulled-1)) set up besides contactd)" [ "$pulled" -gt 1 ]
check "dpkg: contactd installed" dpkg-query -W -f='${Status}' contactd
dpkg-query -W -f='${Status}\n' contactd | grep -q 'install ok installed' || bad "dpkg status: $(dpkg-query -W -f='${Status}' contactd)"
check "the user contactd exists (sysusers.d entry, no useradd)" id contactd
check "its shell is nologin, no home" bash -c '[[ "$(getent passwd contactd | cut -d: -f6,7)" =~ ^/:/(usr/)?s?bin/nologin$ ]]'
check "unit /lib/systemd/system/contactd.service installed" [ -f /lib/systemd/system/contactd.service ]
check "not enabled on install" [ "$(systemctl is-enabled contactd 2>&1)" = disabled ]
check "not started on install" [ "$(prop contactd ActiveState)" = inactive ]
conff=$(dpkg-query -W -f='${Conffiles}\n' contactd | awk 'NF{print $1}')
check "/etc/contactd/contactd.yaml.example is a conffile" grep -qx /etc/contactd/contactd.yaml.example <<<"$conff"
for f in /usr/bin/contactd /usr/bin/contactd-monitor /usr/bin/contactd-replay /usr/bin/contactd-keygen /usr/share/contactd/rig.yaml \
         /usr/share/doc/contactd/docs/service.md /usr/share/doc/contactd/copyright \
         /usr/lib/python3/dist-packages/contactd/status_t.py /usr/share/java/contactd-lcmtypes.jar \
         /usr/lib/sysusers.d/contactd.conf; do
  check "package ships $f" [ -s "$f" ]
done
check "the packaged daemon's default is /usr's (contactd --help)" bash -c 'contactd --help | grep -q " /usr/share/contactd/rig.yaml"'
ip route add 239.255.76.67/32 dev lo
bed_config
replay_start /usr/bin/contactd-replay
systemctl enable --now contactd > "$D/enable.out" 2>&1
check "systemctl enable --now contactd" [ $? -eq 0 ]
check "the packaged service is active (READY received)" wait_for $START_S active || why
st=$(monitor 20)
check "a subscriber outside the unit gets its status" [ -n "$st" ]
check "the packaged service reads the buses (frames on every bus)" \
  jqe '.status.bus_frames | length == 4 and all(. > 0)' <<<"${st:-null}"
replay_stop
files=$(dpkg -L contactd)
systemctl stop contactd
step "apt remove"
DEBIAN_FRONTEND=noninteractive apt-get remove -y contactd > "$D/remove.out" 2>&1
check "apt remove contactd succeeds" [ $? -eq 0 ]
check "dpkg: config-files only" bash -c "dpkg-query -W -f='\${Status}' contactd | grep -q 'config-files'"
left=()
while IFS= read -r f; do
  [ -d "$f" ] && continue              # shared directories (and /lib, a link to one)
  [ -e "$f" ] || [ -L "$f" ] || continue
  grep -qx -- "$f" <<<"$conff" || left+=("$f")
done <<<"$files"
check "nothing of the package is left but its conffiles (${#left[@]} other files: ${left[*]:0:5})" [ ${#left[@]} -eq 0 ]
kept=0; for f in $conff; do [ -f "$f" ] && kept=$((kept+1)); done
check "its $(wc -w <<<"$conff") conffiles are kept" [ "$kept" -eq "$(wc -w <<<"$conff")" ]
systemctl daemon-reload
check "the unit is gone from systemd" [ "$(prop contactd LoadState)" = not-found ]
check "no contactd process left" bash -c '! grep -qx contactd /proc/[0-9]*/comm 2>/dev/null'
DEBIAN_FRONTEND=noninteractive apt-get purge -y contactd > "$D/purge.out" 2>&1
check "apt purge removes the conffiles too" bash -c '[ ! -e /etc/contactd/contactd.yaml.example ] && ! dpkg-query -W contactd 2>/dev/null | grep -q .'
rm -f /etc/contactd/contactd.yaml; rmdir /etc/contactd 2>/dev/null
systemctl reset-failed contactd 2>/dev/null
fi

# ---------------------------------------------------------------------------
step "make install PREFIX=/usr/local, as docs/service.md says"
# run.sh ran `make install PREFIX=/usr/local DESTDIR=$D/stage` on the build
# tree; copied in whole, that is what the same command puts on a robot PC.
cp -a "$D/stage/." /
systemd-sysusers
check "systemd-sysusers (make install's sysusers.d entry) creates contactd" id contactd
cp /etc/contactd/contactd.yaml.example /etc/contactd/contactd.yaml
bed_config
# Signed outputs, as docs/service.md says: the pair from contactd-keygen, the
# signing key the service user's, both named in the configuration.
contactd-keygen /etc/contactd/output.key > "$D/keygen.out" 2>&1
check "contactd-keygen /etc/contactd/output.key ($(head -c 200 "$D/keygen.out"))" [ -s /etc/contactd/output.key.pub ]
chown contactd:contactd /etc/contactd/output.key
sed -i -e 's|^  # sign_key: /etc/contactd/output.key$|  sign_key: /etc/contactd/output.key|' \
       -e 's|^  # public_key: /etc/contactd/output.key.pub$|  public_key: /etc/contactd/output.key.pub|' /etc/contactd/contactd.yaml
check "the configuration names both keys" bash -c "grep -qx '  sign_key: /etc/contactd/output.key' /etc/contactd/contactd.yaml && grep -qx '  public_key: /etc/contactd/output.key.pub' /etc/contactd/contactd.yaml"
# (as the service user: a key is read only from a file its reader owns)
check "contactd --check on the installed configuration" \
  runuser -u contactd -- contactd --check --quiet --config /etc/contactd/contactd.yaml
check "the installed daemon's default is /usr/local's (contactd --help)" \
  bash -c 'contactd --help | grep -q " /usr/local/share/contactd/rig.yaml"'
systemctl daemon-reload
unit=/usr/local/lib/systemd/system/contactd.service
check "systemd loads the unit from $unit" [ "$(prop contactd FragmentPath)" = $unit ]
systemd-analyze verify $unit > "$D/verify.out" 2>&1
check "systemd-analyze verify: no complaint ($(head -c 300 "$D/verify.out"))" [ ! -s "$D/verify.out" ]
systemd-analyze security contactd > "$D/security.out" 2>&1
exposure=$(sed -n 's/.*Overall exposure level for contactd.service: \([0-9.]*\).*/\1/p' "$D/security.out")
check "systemd-analyze security on the loaded unit: exposure $exposure <= 2.0" awk -v e="${exposure:-99}" 'BEGIN{exit !(e <= 2.0)}'

# What the bed lacks: a CPU of its own. Its kernel is a process of the
# host, which on a loaded host (load 12-20 on 2 cores) leaves it without the
# CPU for seconds: the shipped 2 s watchdog then kills a healthy loop
# (journal: "Watchdog timeout" right after a start, seen in this bed). The
# drop-in widens it for the bed only; the watchdog check below still stalls
# the loop and measures the restart against this value.
mkdir -p /etc/systemd/system/contactd.service.d
printf '[Service]\n# the test bed: its kernel loses the CPU for seconds on a loaded host\nWatchdogSec=15s\nTimeoutStartSec=%ss\n' "$START_S" \
  > /etc/systemd/system/contactd.service.d/10-test-bed.conf
systemctl daemon-reload
replay_start /usr/local/bin/contactd-replay
t_start=$(mark "start")
systemctl enable --now contactd > "$D/enable2.out" 2>&1
check "systemctl enable --now contactd" [ $? -eq 0 ]
check "active: Type=notify READY received" wait_for $START_S active || why
t_ready=$(jfirst "$t_start" '^Started contactd.service')
check "systemd logged the start at READY" [ -n "$t_ready" ]
pid=$(mainpid)
# What the start said (the real-time set-up's report among it), and each thread's policy.
journalctl -u contactd -o cat | grep -v '^  ' | tail -12 | sed 's/^/    /'
for t in /proc/$pid/task/*; do echo "    thread $(cat "$t/comm"): $(chrt -p "${t##*/}" 2>&1 | head -1)"; done
check "STATUS= says SCHED_FIFO ($(prop contactd StatusText))" bash -c '[[ "$(systemctl show -p StatusText --value contactd)" == *"(SCHED_FIFO)"* ]]'
check "the loop thread runs SCHED_FIFO ($(rt_policy "$pid"))" [ "$(rt_policy "$pid")" = SCHED_FIFO ]
check "its memory is locked (VmLck $(vmlck_kb "$pid") kB)" [ "$(vmlck_kb "$pid")" -gt 0 ]
check "it runs as contactd" [ "$(stat -c %U "/proc/$pid")" = contactd ]
st=$(monitor 20)
check "LCM: a subscriber outside the unit gets the status" [ -n "$st" ]
check "status: realtime and memory locked" jqe '.status.realtime and .status.memory_locked' <<<"${st:-null}"
check "status: signed (a 64-byte signature)" jqe '.status.nsig == 64' <<<"${st:-null}"
check "status: frames read on all 4 buses ($(jq -c '.status.bus_frames' <<<"${st:-null}"))" \
  jqe '.status.bus_frames | length == 4 and all(. > 0)' <<<"${st:-null}"
check "residuals and contacts reach it too ($(jq -c '.received' <<<"${st:-null}"))" \
  jqe '.received.residual > 0 and .received.contacts > 0' <<<"${st:-null}"
# Every line of one start once: the daemon writes each to stderr once; a
# second copy would be the journal's (a console forward, a syslog loop).
inv=$(prop contactd InvocationID)
dups=$(journalctl "_SYSTEMD_INVOCATION_ID=$inv" -o cat | sort | uniq -d | head -3)
check "journal: every line of the start once${dups:+ (twice: $dups)}" [ -z "$dups" ]
check "journal: the start-up report is there (bus loads)" bash -c "journalctl -u contactd -o cat | grep -q 'running at 1000 Hz'"

step "IPAddressDeny/Allow"
# What the filter does to LCM: a drop-in that denies everything must lose the
# messages (or the test could not tell a working filter from an absent one),
# and so must the unit's former allow list, localhost alone: the egress
# filter judges a datagram by its destination, and LCM's is the group's.
ipfilter() {
  mkdir -p /run/systemd/system/contactd.service.d
  printf '[Service]\nIPAddressAllow=\n%s\n' "$1" > /run/systemd/system/contactd.service.d/50-test-ipfilter.conf
  systemctl daemon-reload; systemctl restart contactd; wait_for $START_S active
}
ipfilter ""
st=$(monitor 5); running=$(prop contactd SubState)
check "positive control: IPAddressDeny=any alone, the service runs ($running) and nothing reaches the subscriber" \
  bash -c "[ $running = running ] && [ ${#st} -eq 0 ]"
ipfilter "IPAddressAllow=localhost"
st=$(monitor 5); running=$(prop contactd SubState)
check "IPAddressAllow=localhost alone: running ($running), LCM's group datagrams lost too" \
  bash -c "[ $running = running ] && [ ${#st} -eq 0 ]"
# Commands on (docs/service.md, "Configure"): the ingress filter judges a
# datagram by its source, and a supervisor on this host sends from loopback.
# The key is read only from a file its reader owns: the daemon's copy is
# contactd's, the supervisor's (root here) its own.
head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > /root/command.key
chmod 600 /root/command.key
install -m 600 -o contactd -g contactd /root/command.key /etc/contactd/command.key
sed -i -e '/^commands:/,/^[a-z]/{s/^  enabled: false/  enabled: true/;s|^  # key_file: /etc/contactd/command.key|  key_file: /etc/contactd/command.key|}' \
  /etc/contactd/contactd.yaml
check "commands on in the configuration (--check)" bash -c \
  "grep -qx '  key_file: /etc/contactd/command.key' /etc/contactd/contactd.yaml && runuser -u contactd -- contactd --check --quiet --config /etc/contactd/contactd.yaml"
# One signed command from outside the unit; any ack (0 done, 1 refused, with
# the daemon's reason) is a datagram each way, 2 is none. The ack is believed
# only with contactd's signature (lcm.public_key of the configuration).
# Up to three tries, as a supervisor retries a command that got no answer:
# once, on a loaded host, a command through the shipped filter went without
# an ack for 10 s (UDP, and the bed's kernel can go without the CPU for
# seconds); a lost command is the sender's to repeat. Each try is a new
# command (a fresh seq). 2 only when every try got no ack: for the positive
# control below, all three are lost.
send_command() {
  local i rc=2
  for i in 1 2 3; do
    contactd-command --key /root/command.key --config /etc/contactd/contactd.yaml \
      --client service-test --timeout "$1" reset_observer > "$D/command.out" 2>&1
    rc=$?
    [ $rc = 2 ] || break
  done
  echo "$rc"
}
rm -f /run/systemd/system/contactd.service.d/50-test-ipfilter.conf
systemctl daemon-reload; systemctl restart contactd; wait_for $START_S active
st=$(monitor 20)
check "the shipped filter (localhost multicast) lets LCM through" [ -n "$st" ]
rc=$(send_command 10)
check "the shipped filter lets a local supervisor's command in and its ack out (exit $rc: $(tr '\n' ' ' < "$D/command.out"))" \
  bash -c "[ $rc = 0 ] || [ $rc = 1 ]"
# Positive control: without 0.0.0.0 (a local sender's source address to a
# group on lo) the status still arrives but the command is lost.
ipfilter "IPAddressAllow=localhost multicast"
st=$(monitor 20); rc=$(send_command 5)
check "positive control: IPAddressAllow=localhost multicast, the status still arrives but the command is lost (exit $rc)" \
  bash -c "[ -n '${st:0:1}' ] && [ $rc = 2 ]"
rm -f /run/systemd/system/contactd.service.d/50-test-ipfilter.conf
systemctl daemon-reload; systemctl restart contactd; wait_for $START_S active

step "watchdog"
# The stall is timed by stall-thread's own CLOCK_MONOTONIC stamp of the
# moment the thread stopped (the journal's monotonic clock): a mark logged
# before it would count the time the bed takes to start stall-thread.
# contactd pings every WatchdogSec/2, and only when the loop ticked since
# its last ping: the first ping after a stall still finds the ticks before
# it, so systemd's timeout comes between WatchdogSec and 1.5 WatchdogSec
# after the stall. Less than WatchdogSec/2 (a margin for the bed's stamps)
# would mean the timeout was not the stall's: that fails.
# (systemctl shows it as a time span, "15s": systemd-analyze gives the µs)
wd_us=$(systemd-analyze timespan "$(prop contactd WatchdogUSec)" | sed -n 's/^ *μs: //p')
pid=$(mainpid)
n0=$(prop contactd NRestarts)
t_mark=$(mark "stall")
"$REPO/build/bin/service/stall-thread" "$pid" contactd-rt 60 > "$D/stall.out" 2>&1 &
stall=$!
check "the loop thread is stalled (the rest of the process runs on)" wait_for 10 grep -q '^stalled' "$D/stall.out"
t_stall=$(sed -n 's/^stalled [0-9]* at \([0-9]*\)$/\1/p' "$D/stall.out")
wait_for $((START_S + 60)) bash -c "[ \"\$(systemctl show -p MainPID --value contactd)\" != $pid ] && [ \"\$(systemctl show -p SubState --value contactd)\" = running ]"
wait $stall 2>/dev/null
t_wd=$(jfirst "$t_mark" 'Watchdog timeout')
t_re=$(jfirst "${t_wd:-$t_mark}" '^Started contactd.service')
check "systemd: watchdog timeout after the stall" [ -n "$t_wd" ]
check "restarted: a new main process, running, restart counted ($(prop contactd NRestarts) after $n0)" \
  bash -c "[ \"\$(systemctl show -p MainPID --value contactd)\" != $pid ] && [ \$(systemctl show -p NRestarts --value contactd) -gt $n0 ]"
check "the stalled process was ended ($(tail -1 "$D/stall.out"))" grep -q '^gone' "$D/stall.out"
if [ -n "$t_stall" ] && [ -n "$t_wd" ] && [ -n "$t_re" ] && [ -n "$wd_us" ]; then
  check "the timeout is the stall's: at least WatchdogSec/2 after it ($(ms "$t_stall" "$t_wd") ms, WatchdogSec $((wd_us / 1000)) ms)" \
    [ $((t_wd - t_stall)) -ge $((wd_us / 2)) ]
  echo "service: figure: watchdog: stall to timeout $(ms "$t_stall" "$t_wd") ms (WatchdogSec $((wd_us / 1000)) ms), timeout to READY again $(ms "$t_wd" "$t_re") ms (RestartSec=1s and a start), stall to READY $(ms "$t_stall" "$t_re") ms (journal time)"
else bad "the watchdog's stamps (stall $t_stall, timeout $t_wd, READY $t_re, WatchdogSec $wd_us µs) not all found"; fi

step "SIGHUP"
pid=$(mainpid)
cp /etc/contactd/contactd.yaml "$D/good.yaml"
sed -i 's/^  rate_hz: 1000/  rate_hz: -1000/' /etc/contactd/contactd.yaml
t_hup=$(mark "hup-broken")
systemctl reload contactd
wait_for 20 bash -c "journalctl -u contactd -o cat | grep -q 'SIGHUP: the configuration is not valid'"
check "SIGHUP with a broken configuration: the reason in the journal, naming the file" \
  bash -c "journalctl -u contactd -o cat | grep 'SIGHUP: the configuration is not valid' | grep -q '/etc/contactd/contactd.yaml'"
sleep 1
check "and the same process keeps running" bash -c "[ \"\$(systemctl show -p MainPID --value contactd)\" = $pid ] && [ \"\$(systemctl show -p SubState --value contactd)\" = running ]"
sed 's/status_hz: 10 /status_hz: 20 /' "$D/good.yaml" > /etc/contactd/contactd.yaml
n0=$(prop contactd NRestarts)
t_hup=$(mark "hup-valid")
systemctl reload contactd
wait_for $START_S bash -c "[ \"\$(systemctl show -p MainPID --value contactd)\" != $pid ] && [ \"\$(systemctl show -p SubState --value contactd)\" = running ]"
check "SIGHUP with a valid configuration: restarted into it (new main process, running)" \
  bash -c "[ \"\$(systemctl show -p MainPID --value contactd)\" != $pid ] && [ \"\$(systemctl show -p SubState --value contactd)\" = running ]"
check "the daemon said why it stopped (configuration valid, exit status 75)" \
  bash -c "jl=\$(journalctl -u contactd -o cat); grep -q 'SIGHUP: /etc/contactd/contactd.yaml is valid; stopping for a restart' <<<\"\$jl\""
check "exit status 75 taken as a requested restart, not a failure" bash -c "! jlines $t_hup | grep -q 'Failed with result'"
st=$(monitor 20)
check "and it publishes again" [ -n "$st" ]

step "SIGTERM"
pid=$(mainpid)
t_stop=$(mark "stop")
systemctl stop contactd
t_stopping=$(jfirst "$t_stop" '^Stopping contactd.service')
t_stopped=$(jfirst "$t_stop" '^(Stopped contactd.service|contactd.service: Deactivated successfully)')
check "stopped cleanly: exit status 0, result success" \
  bash -c "[ \"\$(systemctl show -p ExecMainStatus --value contactd)\" = 0 ] && [ \"\$(systemctl show -p Result --value contactd)\" = success ]"
check "no kill after TimeoutStopSec (journal)" bash -c "! jlines $t_stop | grep -qE 'timed out|Killing process'"
if [ -n "$t_stopping" ] && [ -n "$t_stopped" ]; then
  stop_ms=$(ms "$t_stopping" "$t_stopped")
  check "stopped within TimeoutStopSec=5s: $stop_ms ms (journal time)" [ "$stop_ms" -lt 5000 ]
  echo "service: figure: SIGTERM to stopped $stop_ms ms (journal time)"
else bad "the stop's journal lines (Stopping/Deactivated) not found"; fi
check "its final words: stopped after ... ticks" bash -c "jlines $t_stop | grep -q 'contactd: stopped after'"
replay_stop

journalctl -b -o short-monotonic > "$D/journal.txt" 2>&1
step "done"
echo "service: exposure ${exposure:-?}"
echo "service: $pass passed, $fail failed"
[ $fail -eq 0 ]
