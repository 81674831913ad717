#!/usr/bin/env python3
"""contactd example supervisor in Python: subscribes to contactd's contacts and
decides a reaction -- STOP, RETRACT, COMPLY or NONE -- per message.

The policy (an example, not a safety function; the C example implements the
same one, see docs/supervisor.md):

  per contact, by segment and force magnitude |f|:
      |f| <  comply_below            -> COMPLY
      comply_below <= |f| < stop_at  -> RETRACT  (along f/|f|, base frame)
      |f| >= stop_at                 -> STOP
  reference rig: base_ft 0/60 N, ui_ft 150/150 N, ee_ft 20/80 N;
  a segment without a rule -> STOP
  whole message: a suppressed segment -> STOP, a state other than RUNNING
  -> STOP, no contact -> NONE; the most severe decision wins.
  no contacts_t for --heartbeat-ms (default 50; the daemon sends 200 Hz),
  the start included -> STOP until they come again.

  supervisor.py [--config FILE] [--url URL] [--network] [--channel C]
                [--rule SEG=C,S]... [--json] [--every] [--count N]
                [--heartbeat-ms MS] [--key FILE [--client NAME]]
                [--pubkey FILE | --unsigned] [--max-skew-ms MS] [--distrust-ms MS]

It believes only contactd (docs/safety.md, "Outputs"): every contacts_t and
ack_t must carry contactd's signature, checked with its public key
(--pubkey, else the configuration's lcm.public_key), be fresh (utime within
--max-skew-ms, 1000, of this host's clock) and, for contacts_t, come after
the last one taken from the same daemon instance. Anything else on those
channels is somebody speaking for contactd: STOP, held for --distrust-ms
(1000) after the last such message; it feeds no heartbeat. --unsigned takes
messages unchecked (log replays, development; never a cell).

Datagrams come through contactd's own receiver (wire/lcmwire.py: every
length checked, loopback only unless lcm.network or --network), not
through the lcm package, whose C receive path a crafted datagram crashes.

The payload at grasp and release (docs/supervisor.md): with --key, the cell
program's gripper events come as lines on stdin and the supervisor tells
contactd what the robot holds, with a signed command, before the robot
moves on:
  grasp PRESET              set_payload PRESET (a preset of payloads.presets)
  grasp MASS CX CY CZ       set_payload with values (kg, m, payloads.link frame)
  release                   clear_payload
  weigh [more]              identify_payload (more: with the earlier poses)
Each ack is printed ("payload ok: ..." with the values applied, or "payload
REFUSED: ..."). A refused set_payload or clear_payload is a STOP: the cell
would otherwise carry a part contactd takes for a contact (or expect one
that is gone).

A datagram is used only if it decodes and encodes back to the same bytes:
lcm-gen's Python decoder raises on a short buffer and reads a negative count
as an empty list, so a crafted message could otherwise pass for an empty one.
"""
import argparse
import json
import math
import os
import select
import signal
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))
sys.path.insert(0, os.path.join(REPO, "wire"))

import lcmwire  # noqa: E402
from contactd import ack_t, command_t, contacts_t, status_t  # noqa: E402

sys.path.insert(0, HERE)
from command import read_key, sign  # noqa: E402

NONE, COMPLY, RETRACT, STOP = 0, 1, 2, 3
NAMES = {NONE: "NONE", COMPLY: "COMPLY", RETRACT: "RETRACT", STOP: "STOP"}
DEFAULT_RULES = {"base_ft": (0.0, 60.0), "ui_ft": (150.0, 150.0), "ee_ft": (20.0, 80.0)}


def parse_rule(spec):
    """'SEG=COMPLY_BELOW,STOP_AT' -> (seg, (comply_below, stop_at))."""
    seg, eq, rest = spec.partition("=")
    parts = rest.split(",")
    if not seg or not eq or len(parts) != 2:
        raise ValueError(f"rule '{spec}': expected SEGMENT=COMPLY_BELOW,STOP_AT (newtons)")
    c, s = float(parts[0]), float(parts[1])
    if not (0 <= c <= s) or not math.isfinite(s):
        raise ValueError(f"rule '{spec}': expected 0 <= COMPLY_BELOW <= STOP_AT, got {c} and {s}")
    return seg, (c, s)


def decide(rules, msg):
    """Returns (action, contact index or -1, |f|, retract direction, reason)."""
    best = (NONE, -1, 0.0, [0.0, 0.0, 0.0], "no contact")
    for i, k in enumerate(msg.contacts):
        f = list(k.force_base)
        mag = math.sqrt(sum(x * x for x in f))
        rule = rules.get(k.segment)
        if rule is None:
            act, why = STOP, f"no rule for segment {k.segment}"
        elif mag >= rule[1]:
            act, why = STOP, f"{mag:.1f} N >= stop limit {rule[1]:.1f} N on {k.segment}"
        elif mag >= rule[0]:
            act, why = RETRACT, f"{mag:.1f} N in [{rule[0]:.1f}, {rule[1]:.1f}) N on {k.segment}"
        else:
            act, why = COMPLY, f"{mag:.1f} N < comply limit {rule[0]:.1f} N on {k.segment}"
        if act > best[0]:
            d = [x / mag for x in f] if act == RETRACT and mag > 0 else [0.0, 0.0, 0.0]
            best = (act, i, mag, d, why)
    if msg.nsuppressed > 0 and best[0] < STOP:
        best = (STOP, -1, 0.0, [0.0, 0.0, 0.0], f"segment {msg.suppressed[0]} suppressed (stale sensor)")
    if msg.state != status_t.STATE_RUNNING and best[0] < STOP:
        why = "daemon in FAULT (observer held)" if msg.state == status_t.STATE_FAULT else \
            f"daemon not RUNNING (state {msg.state})"
        best = (STOP, -1, 0.0, [0.0, 0.0, 0.0], why)
    return best


def decode_checked(data):
    """contacts_t from a datagram, or None with the reason when it is not exactly one."""
    try:
        msg = contacts_t.decode(data)
        if msg.encode() != bytes(data):
            return None, "does not encode back to the same bytes (malformed counts or strings)"
        return msg, ""
    except Exception as e:   # struct.error, ValueError, UnicodeError: all mean "not one"
        return None, f"{type(e).__name__}: {e}"



def lcm_section(path):
    """URL, the contacts, command and ack channels and lcm.network from a
    contactd configuration's `lcm:` section."""
    doc = lcmwire.load_config(path)
    sec = doc.get("lcm") or {}
    chans = sec.get("channels") or {}
    return (sec.get("url", ""), chans.get("contacts") or sec.get("contacts_channel") or "CONTACTD_CONTACTS",
            chans.get("command", "CONTACTD_COMMAND"), chans.get("ack", "CONTACTD_ACK"),
            sec.get("network") is True, key_path(path, sec.get("public_key")))


def key_path(config, name):
    """A file the configuration names: absolute, or beside the configuration."""
    if not name:
        return None
    return name if os.path.isabs(name) else os.path.join(os.path.dirname(os.path.abspath(config)), name)


def cell_command(line):
    """A gripper event of the cell program -> (command, target, params), or
    None with the reason."""
    w = line.split()
    try:
        if w[:1] == ["grasp"] and len(w) == 2:
            return ("set_payload", w[1], []), ""
        if w[:1] == ["grasp"] and len(w) == 5:
            return ("set_payload", "", [float(x) for x in w[1:]]), ""
        if w == ["release"]:
            return ("clear_payload", "", []), ""
        if w == ["weigh"]:
            return ("identify_payload", "", []), ""
        if w == ["weigh", "more"]:
            return ("identify_payload", "", [1.0]), ""
    except ValueError:
        pass
    return None, "expected grasp PRESET | grasp MASS CX CY CZ | release | weigh [more]"


def main():
    ap = argparse.ArgumentParser(description="contactd example supervisor (Python)")
    ap.add_argument("--config")
    ap.add_argument("--url")
    ap.add_argument("--network", action="store_true",
                    help="take datagrams from other hosts too (default: lcm.network; else loopback only)")
    ap.add_argument("--channel")
    ap.add_argument("--rule", action="append", default=[])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--every", action="store_true")
    ap.add_argument("--count", type=int, default=0)
    ap.add_argument("--heartbeat-ms", type=float, default=50.0)
    ap.add_argument("--key", help="command key: take gripper events on stdin (docs/supervisor.md)")
    ap.add_argument("--client", default="cell-%d" % os.getpid())
    ap.add_argument("--pubkey", help="contactd's public key (default: lcm.public_key)")
    ap.add_argument("--unsigned", action="store_true", help="believe unsigned messages (never on a cell)")
    ap.add_argument("--max-skew-ms", type=float, default=1000.0)
    ap.add_argument("--distrust-ms", type=float, default=1000.0)
    a = ap.parse_args()
    if not (0 < a.heartbeat_ms <= 600000):
        sys.exit(f"supervisor.py: --heartbeat-ms: expected 0 < MS <= 600000, got {a.heartbeat_ms}")

    url, channel, ch_cmd, ch_ack, network, pubkey = "", "CONTACTD_CONTACTS", "CONTACTD_COMMAND", "CONTACTD_ACK", \
        False, None
    named = a.config or os.environ.get("CONTACTD_CONFIG")
    config = named or os.path.join(REPO, "config", "rig.yaml")
    if named and not os.path.exists(named):
        sys.exit(f"supervisor.py: {named}: no such configuration file")
    if os.path.exists(config):
        try:
            url, channel, ch_cmd, ch_ack, network, pubkey = lcm_section(config)
        except (OSError, ValueError, AttributeError) as e:
            sys.exit(f"supervisor.py: {e}")
    key = None
    if a.key:
        try:
            key = read_key(a.key)
        except (OSError, ValueError) as e:
            sys.exit(f"supervisor.py: --key: {e}")
    rules = dict(DEFAULT_RULES)
    try:
        for r in a.rule:
            seg, lim = parse_rule(r)
            rules[seg] = lim
    except ValueError as e:
        sys.exit(f"supervisor.py: --rule: {e}")

    for name, v in (("--max-skew-ms", a.max_skew_ms), ("--distrust-ms", a.distrust_ms)):
        if not (0 < v <= 600000):
            sys.exit(f"supervisor.py: {name}: expected 0 < MS <= 600000, got {v}")
    pubkey = a.pubkey or pubkey
    verifier = None
    if a.unsigned:
        print("supervisor.py: --unsigned: messages are believed unchecked; never on a cell", file=sys.stderr)
    elif not pubkey:
        sys.exit("supervisor.py: no public key to check contactd's signatures: give --pubkey FILE or "
                 "lcm.public_key (contactd-keygen makes a pair; docs/safety.md)")
    else:
        try:
            verifier = lcmwire.Verifier(pubkey)
        except (OSError, ValueError) as e:
            sys.exit(f"supervisor.py: --pubkey: {e}")
    fresh = lcmwire.Fresh(int(a.max_skew_ms * 1000))
    url = a.url or url
    channel = a.channel or channel
    try:
        lc = lcmwire.Receiver(url, local_only=not (a.network or network))
        tx = lcmwire.Sender(url) if a.key else None
    except (OSError, ValueError) as e:
        sys.exit(f"supervisor.py: {e}")
    state = {"seen": 0, "last": None, "rx": None, "lost": False, "tick": -1, "bad": 0, "spoofs": 0,
             "distrust_until": 0.0}
    t0 = time.monotonic()

    def emit(tick, act, k, mag, d, why):
        if a.json:
            print(json.dumps({"tick": tick, "decision": NAMES[act], "segment": k.segment if k else "",
                              "link": k.link if k else "", "force": mag, "direction": d, "reason": why}),
                  flush=True)
        else:
            line = f"tick {tick} {NAMES[act]:<7}"
            if k:
                line += f" segment {k.segment} link {k.link or '-'} |f| {mag:.1f} N"
            if act == RETRACT:
                line += " retract along [%.2f %.2f %.2f]" % tuple(d)
            print(f"{line}  ({why})", flush=True)

    def spoofed(what):
        """A message on contactd's channels that contactd did not send (or
        not now): STOP, held for --distrust-ms."""
        state["spoofs"] += 1
        state["distrust_until"] = time.monotonic() + a.distrust_ms / 1000.0
        if not a.every and state["last"] == STOP and state["spoofs"] > 1:
            return
        state["last"] = STOP
        emit(state["tick"], STOP, None, 0.0, [0.0, 0.0, 0.0], f"not from contactd: {what}")

    def authentic(ch, data, msg, kind):
        if verifier is None:
            return True
        r = verifier.verify(ch, data)
        if r != "ok" or msg.nsig != lcmwire.SIG_BYTES:
            spoofed(f"{kind} {lcmwire.SIG_NAMES[r] if r != 'ok' else 'signature not where it belongs'}")
            return False
        why = fresh.time(msg.utime)
        if why:
            spoofed(f"{kind} {why} (utime {msg.utime})")
            return False
        return True

    def on_contacts(ch, data):
        msg, bad = decode_checked(data)
        if msg is None:   # another type, or a crafted one: say so, keep going
            state["bad"] += 1
            print(f"supervisor.py: {ch}: not a contacts_t message ({bad})", file=sys.stderr, flush=True)
            return
        if not authentic(ch, data, msg, "contacts_t"):
            return
        if verifier is not None:
            why = fresh.take(msg.instance, msg.seq, msg.utime)
            if why:
                spoofed(f"contacts_t {why} (seq {msg.seq})")
                return
        state["rx"], state["lost"], state["tick"] = time.monotonic(), False, msg.tick
        act, idx, mag, d, why = decide(rules, msg)
        if time.monotonic() < state["distrust_until"] and act < STOP:
            act, idx, mag, d, why = STOP, -1, 0.0, [0.0, 0.0, 0.0], \
                f"a message not from contactd within the last {a.distrust_ms:.0f} ms"
        state["seen"] += 1
        if not a.every and act == state["last"]:
            return
        state["last"] = act
        emit(msg.tick, act, msg.contacts[idx] if idx >= 0 else None, mag, d, why)

    def check_heartbeat():
        since = time.monotonic() - (state["rx"] if state["rx"] is not None else t0)
        if state["lost"] or since * 1e3 < a.heartbeat_ms:
            return
        state["lost"], state["last"] = True, STOP
        why = (f"no contacts_t for {since * 1e3:.0f} ms (heartbeat lost)" if state["rx"] is not None
               else "no contacts_t yet (no heartbeat)")
        emit(state["tick"], STOP, None, 0.0, [0.0, 0.0, 0.0], why)

    # The payload at grasp and release: a signed command per gripper event,
    # its ack reported; a refusal to change the payload stops the cell.
    pending = {}
    seq = [time.time_ns() // 1000]

    def send(cmd, target, params):
        seq[0] = max(seq[0] + 1, time.time_ns() // 1000)
        m = command_t()
        m.utime, m.seq, m.client = time.time_ns() // 1000, seq[0], a.client
        m.command, m.target, m.params = cmd, target, list(params)
        m.nparams = len(m.params)
        tx.publish(ch_cmd, sign(m, key).encode())
        pending[m.seq] = (cmd, target)

    def on_ack(ch, data):
        try:
            k = ack_t.decode(data)
            if k.encode() != bytes(data):
                return
        except Exception:
            return
        if k.client != a.client or k.seq not in pending:
            return
        # A forged ack must not decide for the daemon: the command stays pending.
        if not authentic(ch, data, k, "ack_t"):
            return
        cmd, target = pending.pop(k.seq)
        if a.json:
            print(json.dumps({"tick": state["tick"], "payload": cmd, "target": target, "success": k.success,
                              "reason": k.reason, "values": list(k.values)}), flush=True)
        else:
            print(f"payload {'ok' if k.success else 'REFUSED'}: {cmd} {target} -> {k.reason}", flush=True)
        if not k.success and cmd in ("set_payload", "clear_payload"):
            state["last"] = STOP
            emit(state["tick"], STOP, None, 0.0, [0.0, 0.0, 0.0],
                 f"{cmd} refused ({k.reason}): the part would read as a contact, or a missing one")

    def read_events():
        while select.select([sys.stdin], [], [], 0)[0]:
            line = sys.stdin.readline()
            if not line:
                return False
            if not line.strip():
                continue
            c, why = cell_command(line)
            if c is None:
                print(f"supervisor.py: stdin: '{line.strip()}': {why}", file=sys.stderr, flush=True)
            else:
                send(*c)
        return True

    lc.subscribe(channel, on_contacts)
    if key is not None:
        lc.subscribe(ch_ack, on_ack)
    # SIGTERM ends the loop between two waits, never inside LCM's handler.
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(1))
    print(f"ready: supervisor.py on {channel}", file=sys.stderr, flush=True)
    events = key is not None
    wire_bad = 0
    try:
        while not stopping and (not a.count or state["seen"] < a.count):
            try:
                lc.handle_timeout(5)
            except OSError as e:
                time.sleep(0.01)  # lets a pending SIGTERM's handler run first
                if stopping:      # SIGTERM interrupted the wait: a normal end
                    break
                sys.exit(f"supervisor.py: receiving from LCM failed ({e})")
            if lc.bad() != wire_bad:
                wire_bad = lc.bad()
                print(f"supervisor.py: {wire_bad} datagrams refused: not valid LCM "
                      f"({', '.join(f'{k} {v}' for k, v in lc.stats.items() if v and k in lcmwire.DROPS[:-1])})",
                      file=sys.stderr, flush=True)
            check_heartbeat()
            if events:
                events = read_events()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
