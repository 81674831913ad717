#!/usr/bin/env python3
"""Sends one signed command to contactd and waits for its ack (docs/lcm.md,
"Signing a command").

  command.py --key FILE [--config FILE] [--url URL] [--network] [--client NAME]
             [--seq N] [--timeout S] [--pubkey FILE] COMMAND [TARGET] [PARAM...]

  e.g. command.py --key /etc/contactd/command.key tare ee_ft
       command.py --key k.hex set_thresholds ee_ft 20 12 5 3
       command.py --key k.hex set_payload part_2kg         (a preset)
       command.py --key k.hex set_payload '' 2.0 0 0 0.025 (mass, com; target '')

The mac is HMAC-SHA256 (Python's hmac module) with the key file's bytes (hex
text) over the command_t encoded with nmac = 0; utime is now (CLOCK_REALTIME,
microseconds) and seq defaults to it, so it grows from one call to the next.
The ack comes through contactd's own receiver (wire/lcmwire.py; loopback
only unless lcm.network or --network).
Exit status: 0 acked ok, 1 refused (the reason on stderr), 2 no ack in time,
3 bad arguments or key."""
import argparse
import hashlib
import hmac
import os
import stat
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))
sys.path.insert(0, os.path.join(REPO, "wire"))

import lcmwire  # noqa: E402
from contactd import ack_t, command_t  # noqa: E402


def read_key(path):
    """The key's bytes; refused when others may read the file (as the daemon
    does), when it is not a regular file, or not 16..64 bytes of hex."""
    return lcmwire.read_key_file(path, "the command key", 16, secret=True, max_bytes=64)


def sign(msg, key):
    """Sets msg.mac to the HMAC-SHA256 of msg encoded without it."""
    msg.nmac, msg.mac = 0, b""
    msg.mac = hmac.new(key, msg.encode(), hashlib.sha256).digest()
    msg.nmac = len(msg.mac)
    return msg


def lcm_section(path):
    doc = lcmwire.load_config(path)
    sec = doc.get("lcm") or {}
    ch = sec.get("channels") or {}
    pk = sec.get("public_key")
    if pk and not os.path.isabs(pk):
        pk = os.path.join(os.path.dirname(os.path.abspath(path)), pk)
    return (sec.get("url", ""), ch.get("command", "CONTACTD_COMMAND"), ch.get("ack", "CONTACTD_ACK"),
            sec.get("network") is True, pk or None)


def main():
    ap = argparse.ArgumentParser(description="send one signed command to contactd")
    ap.add_argument("--key", required=True)
    ap.add_argument("--config")
    ap.add_argument("--url")
    ap.add_argument("--network", action="store_true")
    ap.add_argument("--pubkey", help="contactd's public key, to believe only its ack (default: lcm.public_key)")
    ap.add_argument("--client", default="cli-%d" % os.getuid())
    ap.add_argument("--seq", type=int)
    ap.add_argument("--timeout", type=float, default=2.0)
    ap.add_argument("command")
    ap.add_argument("target", nargs="?", default="")
    ap.add_argument("params", nargs="*", type=float)
    a = ap.parse_args()
    try:
        key = read_key(a.key)
    except (OSError, ValueError) as e:
        print(f"command.py: {e}", file=sys.stderr)
        return 3
    url, ch_cmd, ch_ack, network, pubkey = "", "CONTACTD_COMMAND", "CONTACTD_ACK", False, None
    config = a.config or os.environ.get("CONTACTD_CONFIG") or os.path.join(REPO, "config", "rig.yaml")
    if os.path.exists(config):
        try:
            url, ch_cmd, ch_ack, network, pubkey = lcm_section(config)
        except (OSError, ValueError, AttributeError) as e:
            print(f"command.py: {e}", file=sys.stderr)
            return 3
    url = a.url or url
    m = command_t()
    m.utime = time.time_ns() // 1000
    m.seq = a.seq if a.seq is not None else m.utime
    m.client, m.command, m.target = a.client, a.command, a.target
    m.params = list(a.params)
    m.nparams = len(m.params)
    sign(m, key)
    try:
        lc = lcmwire.Receiver(url, local_only=not (a.network or network))
        tx = lcmwire.Sender(url)
    except (OSError, ValueError) as e:
        print(f"command.py: {e}", file=sys.stderr)
        return 3
    pubkey = a.pubkey or pubkey
    verifier = None
    if pubkey:
        try:
            verifier = lcmwire.Verifier(pubkey)
        except (OSError, ValueError) as e:
            print(f"command.py: --pubkey: {e}", file=sys.stderr)
            return 3
    got, forged = [], []

    def on_ack(ch, data):
        try:
            k = ack_t.decode(data)
            if k.encode() != bytes(data):
                return
        except Exception:
            return
        if k.seq == m.seq and k.client == m.client:
            # Only contactd's answer counts: a forged one is reported and ignored.
            if verifier is not None and (k.nsig != lcmwire.SIG_BYTES or verifier.verify(ch, data) != "ok"):
                forged.append(k)
                return
            got.append(k)

    lc.subscribe(ch_ack, on_ack)
    tx.publish(ch_cmd, m.encode())
    end = time.monotonic() + a.timeout
    while not got and time.monotonic() < end:
        lc.handle_timeout(50)
    if forged:
        print(f"command.py: {len(forged)} acks for this command not signed by contactd were ignored", file=sys.stderr)
    if not got:
        print(f"command.py: no ack for {m.client} {m.seq} within {a.timeout:g} s", file=sys.stderr)
        return 2
    if verifier is None:
        print("command.py: the ack is not checked (no public key: --pubkey or lcm.public_key)", file=sys.stderr)
    print(got[0].reason)
    if got[0].nvalues:   # what the command put in force (ack_t.values)
        print("values " + " ".join("%.9g" % v for v in got[0].values))
    return 0 if got[0].success else 1


if __name__ == "__main__":
    sys.exit(main())
