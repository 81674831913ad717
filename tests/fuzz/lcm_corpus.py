#!/usr/bin/env python3
"""Seed corpora for the LCM decode fuzzers: valid encoded messages of every
project type (with empty, one and several elements in each variable array),
written as DIR/fuzz_lcm_<type>/seed_<n>.

  lcm_corpus.py DIR"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "tests", "unit", "tools"))
import fixtures as fx  # noqa: E402
from contactd import ack_t, command_t, contact_t, event_t, status_t  # noqa: E402


def command(n):
    m = command_t()
    m.utime, m.seq, m.client = 1_700_000_000_000_000 + n, n, "seed"
    m.command, m.target = ["tare", "reset_observer", "set_thresholds"][n % 3], ["", "ee_ft", "base_ft"][n % 3]
    m.params = [10.0, 5.0, 2.0, 1.0][: 4 * (n % 3 == 2)]
    m.nparams = len(m.params)
    m.mac = bytes(range(32)) if n % 2 else b""
    m.nmac = len(m.mac)
    return m


def ack(n):
    m = ack_t()
    m.utime, m.seq, m.client, m.command, m.success, m.reason = n, n, "seed", "tare", bool(n % 2), "ok" * n
    return m


def event(n):
    m = event_t()
    m.utime, m.tick, m.seq, m.kind, m.coalesced, m.state = n, n, n, n % 4 + 1, n % 2, 1
    m.segment, m.link, m.flags = "ee_ft", "panda_hand" * (n % 2), 17
    m.force_base, m.point_base = [1.0, 2.0, 3.0], [0.1, 0.2, 0.3]
    m.from_state, m.to_state, m.cause = 1, 2, "sensor ee_ft stale" * (n % 2)
    return m


def status(n):
    m = fx.status(100 + n)
    m.sensor_problem = ["", "stale", "fault bits 0x01"][: m.nsensors]
    m.sensor_seq_gaps = [n, 0, 1][: m.nsensors]
    m.sensor_seq_repeats = [0, n, 2][: m.nsensors]
    m.njoints = n % 3
    m.joint_names = ["panda_joint%d" % i for i in range(m.njoints)]
    m.joint_problem = ["" for _ in range(m.njoints)]
    m.joint_seq_gaps = [0] * m.njoints
    m.joint_seq_repeats = [0] * m.njoints
    m.joint_torn = [n] * m.njoints
    m.joint_boots = [1] * m.njoints
    m.nsegments = 2
    m.segment_names = ["base_ft", "ee_ft"]
    m.force_on, m.force_off, m.moment_on, m.moment_off = [20.0, 8.0], [12.0, 5.0], [6.0, 2.0], [4.0, 1.2]
    m.last_accepted, m.last_refused = "seed 1 tare", "x 2 reset_observer: refused"
    return m


def contact(n):
    return fx.contact("ee_ft", "panda_hand", [0.1 * n, 0.2, 0.3], [1.0, -2.0, 3.0])


def contacts(n):
    m = fx.contacts(n, [contact(k) for k in range(n)], suppressed=["ui_ft"] * (n % 2))
    m.seq, m.events_seq = n, n // 2
    return m


MAKERS = {"ack_t": ack, "command_t": command, "contact_t": contact, "contacts_t": contacts,
          "event_t": event, "residual_t": fx.residual, "status_t": status}


def main():
    root = sys.argv[1]
    for name, make in MAKERS.items():
        d = os.path.join(root, "fuzz_lcm_" + name)
        os.makedirs(d, exist_ok=True)
        for n in range(4):
            with open(os.path.join(d, "seed_%d" % n), "wb") as f:
                f.write(make(n).encode())


if __name__ == "__main__":
    main()
