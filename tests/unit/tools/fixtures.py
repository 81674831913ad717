"""Synthetic contactd LCM messages for the tools' tests, and a field-by-field
comparison of a message with its JSON rendering."""
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))

from contactd import contact_t, contacts_t, residual_t, status_t  # noqa: E402

JOINTS = ["panda_joint%d" % i for i in range(1, 8)]
SENSORS = ["base_ft", "ui_ft", "ee_ft"]
BUSES = ["joints_a", "joints_b", "ft_base", "ft_arm"]


def status(tick):
    m = status_t()
    m.utime = 1_000_000 + tick * 125
    m.tick = tick
    m.state = status_t.STATE_DEGRADED
    m.state_name = "DEGRADED"
    m.cause = 'sensor ui_ft stale (age 2100 us > 1000 us) "quoted" \\ back'
    m.transition_tick = tick - 7
    m.transitions = 3
    m.is_transition = bool(tick % 2)
    m.rate_hz = 8000.0
    m.realtime = True
    m.memory_locked = False
    m.overruns = 2
    m.wake_p50_ns, m.wake_p99_ns, m.wake_p999_ns, m.wake_max_ns = 5100, 21000, 47000, 93000
    m.compute_p50_ns, m.compute_p99_ns, m.compute_max_ns = 3000, 9000, 15000
    m.ring_drops = 1
    m.publish_errors = 0
    m.observer_resets = 1
    m.nbuses = len(BUSES)
    m.bus_names = list(BUSES)
    m.bus_state = ["active", "warning", "active", "bus-off"]
    m.bus_frames = [tick * 4 + i for i in range(4)]
    m.bus_drops = [0, 1, 2, 3]
    m.bus_errors = [0, 0, 5, 0]
    m.bus_bad_frames = [0, 0, 0, 9]
    m.bus_wrong_frames = [0, 3, 0, 0]
    m.bus_off_refuted = [0, 0, 0, 1]
    m.bus_load_pct = [52.5, 52.5, 61.25, 0.1 + 0.2]
    m.nsensors = 3
    m.sensor_names = list(SENSORS)
    m.sensor_stale = [False, True, False]
    m.sensor_age_us = [80, 2100, -1]
    m.bias_source = ["config", "auto", "tare"]
    m.joints_stale = 0
    m.commands_received = 4
    m.commands_rejected = 1
    m.sensor_problem = ["", "stale", ""]
    m.sensor_seq_gaps = [0, 3, 1]
    m.sensor_seq_repeats = [1, 0, 0]
    m.njoints = 2
    m.joint_names = ["panda_joint1", "panda_joint2"]
    m.joint_problem = ["", "fault bits 0x81"]
    m.joint_seq_gaps = [5, 0]
    m.joint_seq_repeats = [0, 2]
    m.future_stamps = 1
    m.clock_steps = 0
    m.nsegments = 3
    m.segment_names = list(SENSORS)
    m.force_on, m.force_off = [20.0, 5.0, 8.0], [12.0, 3.0, 5.0]
    m.moment_on, m.moment_off = [6.0, 1.0, 2.0], [4.0, 0.6, 1.2]
    m.commands_enabled = True
    m.commands_malformed = 3
    m.commands_unauthenticated = 2
    m.commands_replayed = 1
    m.commands_rate_limited = 0
    m.last_accepted = "cell 7 tare ee_ft"
    m.last_accepted_utime = 1_000_000 + tick * 125 - 10
    m.last_refused = 'attacker 3 set_thresholds ee_ft: refused: not authenticated (wrong mac) "q"'
    m.last_refused_utime = 1_000_000 + tick * 125 - 5
    m.events_seq = tick // 3
    m.events_coalesced = 0
    m.bus_tx_frames = [tick, 0, 2 * tick, 0]
    m.bus_tx_unsent = [0, 0, 1, 0]
    m.bus_tx_full = [0, 0, 1, 0]
    m.sensor_torn = [0, 2, 0]
    m.sensor_boots = [0, 0, 1]
    m.joint_torn = [0, 1]
    m.joint_boots = [3, 0]
    m.held_ticks = tick // 5
    return m


def residual(tick):
    m = residual_t()
    m.utime = 1_000_000 + tick * 125
    m.tick = tick
    m.dt = 125e-6
    m.state = status_t.STATE_RUNNING
    m.njoints = 7
    m.joint_names = list(JOINTS)
    m.joint_residual = [0.1 * (i + 1) * math.sin(tick * 1e-3 + i) for i in range(7)]
    m.q = [0.3 * i - 1.0 + 1e-17 * tick for i in range(7)]
    m.qd = [1e-3 * i for i in range(7)]
    m.tau = [-2.5 * i + 1.0 / 3.0 for i in range(7)]
    m.joint_valid = [True] * 6 + [False]
    m.nsensors = 3
    m.sensor_names = list(SENSORS)
    m.residual_sensor = [[s + 0.1 * c + 1e-6 * tick for c in range(6)] for s in range(3)]
    m.residual_base = [[-(s + 0.01 * c) * math.pi for c in range(6)] for s in range(3)]
    m.measured = [[171.0 * (s == 0) + c / 7.0 for c in range(6)] for s in range(3)]
    m.sensor_age_us = [10, 20, 30]
    m.sensor_valid = [True, False, True]
    return m


def contact(seg, link, point, force, flags=contact_t.FLAG_LOCALIZED, onset=0):
    k = contact_t()
    k.segment = seg
    k.link = link
    k.onset_tick = onset
    k.flags = flags
    k.point_base = list(point)
    k.point_link = [x * 0.5 for x in point]
    k.force_base = list(force)
    k.moment_base = [point[1] * force[2] - point[2] * force[1],
                     point[2] * force[0] - point[0] * force[2],
                     point[0] * force[1] - point[1] * force[0]]
    k.moment_unexplained = [1e-4, -2e-4, 3e-4]
    k.alpha = -0.0125
    k.exit_point_base = [x + 0.05 for x in point]
    k.exit_link = link + "_exit" if link else ""
    return k


def contacts(tick, items, state=status_t.STATE_RUNNING, suppressed=()):
    m = contacts_t()
    m.utime = 1_000_000 + tick * 125
    m.tick = tick
    m.state = state
    m.suppressed = list(suppressed)
    m.nsuppressed = len(m.suppressed)
    m.contacts = list(items)
    m.ncontacts = len(m.contacts)
    m.seq = tick
    m.events_seq = 0
    return m


def _plain(v):
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "__slots__"):
        return {k: _plain(getattr(v, k)) for k in v.__slots__}
    return v


def compare(msg, js, path=""):
    """Every field of msg must equal js[field] exactly (floats bit for bit:
    the monitor prints 17 significant digits). Returns a list of differences."""
    want = _plain(msg)
    diffs = []

    def walk(w, g, p):
        if isinstance(w, dict):
            if not isinstance(g, dict):
                diffs.append(f"{p}: expected an object, got {g!r}")
                return
            for k, v in w.items():
                if k not in g:
                    diffs.append(f"{p}.{k}: missing")
                else:
                    walk(v, g[k], f"{p}.{k}")
        elif isinstance(w, list):
            if not isinstance(g, list) or len(g) != len(w):
                diffs.append(f"{p}: expected {w!r}, got {g!r}")
                return
            for i, (a, b) in enumerate(zip(w, g)):
                walk(a, b, f"{p}[{i}]")
        elif isinstance(w, (bytes, bytearray)):
            if g != bytes(w).hex():
                diffs.append(f"{p}: expected {bytes(w).hex()!r}, got {g!r}")
        elif isinstance(w, bool) or isinstance(g, bool):
            if bool(w) != g or not isinstance(g, bool):
                diffs.append(f"{p}: expected {bool(w)!r}, got {g!r}")
        elif isinstance(w, float):
            if not isinstance(g, (int, float)) or float(g) != w:
                diffs.append(f"{p}: expected {w!r}, got {g!r}")
        elif w != g:
            diffs.append(f"{p}: expected {w!r}, got {g!r}")

    walk(want, js, path)
    return diffs


def crafted_contacts():
    """contacts_t datagrams that crash unguarded decoders: a suppressed
    string of length 0xFFFFFFFF, and ncontacts 2^31-1 with nothing behind."""
    import struct
    h = contacts(0, []).encode()[:8]
    head = h + struct.pack(">qqqbq", 1, 2, 3, 1, 0)
    return [head + struct.pack(">iI", 1, 0xFFFFFFFF) + b"x\0",
            head + struct.pack(">ii", 0, 0x7FFFFFFF)]


class Signer:
    """Signs messages as the daemon does (wire/sign.h), for the tests that
    play contactd: a key pair from contactd-keygen, libsodium through ctypes.
    signed(channel, msg) -> the datagram payload; fresh(m) stamps m with
    this host's clock."""

    def __init__(self, directory, keygen=os.path.join(REPO, "build", "bin", "contactd-keygen"), name="out.key"):
        import ctypes
        import subprocess
        sys.path.insert(0, os.path.join(REPO, "wire"))
        import lcmwire
        self.lcmwire, self.ctypes = lcmwire, ctypes
        self.key = os.path.join(directory, name)
        self.pub = self.key + ".pub"
        subprocess.run([keygen, "--force", self.key], check=True, capture_output=True)
        seed = lcmwire.read_key_file(self.key, "the signing key", 32, secret=True)
        self.lib = lcmwire._libsodium()
        self.pk, self.sk = ctypes.create_string_buffer(32), ctypes.create_string_buffer(64)
        self.lib.crypto_sign_seed_keypair(self.pk, self.sk, seed)

    def sign_bytes(self, channel, data):
        import hashlib
        data = bytes(data)
        assert data[-2:] == b"\0\0", "a message to sign ends with nsig = 0"
        m = self.lcmwire.SIG_DOMAIN + channel.encode() + b"\0" + hashlib.blake2b(data, digest_size=32).digest()
        sig = self.ctypes.create_string_buffer(64)
        self.lib.crypto_sign_detached(sig, None, m, self.ctypes.c_ulonglong(len(m)), self.sk)
        return data[:-2] + b"\x00\x40" + sig.raw

    def signed(self, channel, msg):
        msg.nsig, msg.sig = 0, b""
        return self.sign_bytes(channel, msg.encode())


def now_us():
    import time
    return time.time_ns() // 1000
