#!/usr/bin/env python3
"""Device simulators on vcan for the HIL tests, each written from its
device's manual (the byte layouts below are the manuals', not contactd's
DBCs, so a DBC that disagreed with the device would fail the test):

  Cia402Drive   a CiA 402 drive: python-canopen's LocalNode serves its EDS
                (SDO, so contactd-canopen can write its PDO mapping; NMT);
                boot-up at power-on, pre-operational until an NMT start,
                then its TPDOs on every SYNC as the mapping in its object
                dictionary says; heartbeat (0x1017); EMCY; statusword.
  AtiFt         the ATI F/T CAN OEM board: silent; a request of opcode 0
                (base << 4, no data) is answered by two frames: status and
                gages 0, 2, 4, then gages 1, 3, 5, big-endian int16.
  Rft           a Robotous RFT: silent until the start command 0x0B to
                0x64, then a 16-byte packet per sample on 0x01 and 0x02
                (0x0B, Fx Fy Fz x 50, Tx Ty Tz x 2000 as big-endian int16,
                the overload status); forgets the start when powered off.
  ODriveAxis    an ODrive axis (CANSimple): encoder estimates (rev, rev/s)
                and torques (N m) at its rates and a heartbeat with its
                error word and state, from power-on, no start needed.

Every simulator can be powered off and on (a reboot: silent, then as at
power-on), and says what it sent last (its truth) for the test to compare
with what contactd publishes.
"""
import math
import random
import sys
import traceback
import struct
import threading
import time

import can
import canopen


class Bus:
    """One interface: a python-canopen Network (its notifier dispatches every
    frame to the subscribers) that the simulators share."""

    def __init__(self, iface):
        self.net = canopen.Network()
        self.net.connect(interface="socketcan", channel=iface)
        self.iface = iface
        self.lock = threading.Lock()

    def send(self, cob_id, data, ext=False):
        with self.lock:
            self.net.bus.send(can.Message(arbitration_id=cob_id, data=bytes(data), is_extended_id=ext))

    def close(self):
        self.net.disconnect()


class Periodic(threading.Thread):
    """Calls fn every period seconds (absolute deadlines) until stop()."""

    def __init__(self, period, fn):
        super().__init__(daemon=True)
        self.period, self.fn = period, fn
        self.ev = threading.Event()
        self.start()

    def run(self):
        t = time.monotonic()
        while not self.ev.is_set():
            t += self.period
            d = t - time.monotonic()
            if d > 0:
                self.ev.wait(d)
            elif d < -10 * self.period:
                t = time.monotonic()  # far behind (the bed's stalls): no burst of catch-up
            if not self.ev.is_set():
                try:
                    self.fn()
                except can.CanError:
                    pass   # a full queue: the next period tries again
                except Exception:  # noqa: BLE001 -- say it, keep the device going
                    traceback.print_exc()
                    sys.stderr.flush()

    def stop(self):
        self.ev.set()


class Cia402Drive:
    """CiA 402 drive on `bus`; joint-side truth (q rad, qd rad/s, tau N m)
    through its gear, encoder and rated torque as its mapping file says."""

    STATUS_ENABLED = 0x0027   # ready, switched on, operation enabled, quick stop off
    STATUS_FAULT = 0x0008

    def __init__(self, bus, node_id, eds, counts_per_rev, gear, rated_mNm=None):
        self.bus, self.id = bus, node_id
        self.node = canopen.LocalNode(node_id, eds)
        # Heartbeats come from this simulator's own thread (the stack's uses
        # the kernel's cyclic sender, which a test bed may lack).
        self.node.nmt.start_heartbeat = self.start_heartbeat
        self.node.nmt.stop_heartbeat = self.stop_heartbeat
        self.node.nmt.update_heartbeat = lambda: None
        bus.net.add_node(self.node)
        bus.net.subscribe(0x80, self.on_sync)
        # The TPDOs as the OD says, read again when an SDO writes them.
        self.pdos = None
        self.node.add_write_callback(self.on_write)
        self.cpr, self.gear = counts_per_rev, gear
        od = self.node.object_dictionary
        self.rated = rated_mNm if rated_mNm is not None else od[0x6076].default
        self.q = self.qd = self.tau = 0.0
        self.fault = False
        self.powered = False
        self.last = None          # (q, qd, tau) as last sent
        self.syncs = 0
        self.hb = None
        self.status_sent = None

    def store_mapping(self, node_cfg, cob_of):
        """The mapping of one node of a contactd-canopen mapping file, as if
        written and stored (0x1010) earlier: its TPDOs, the others off, its
        heartbeat time. cob_of(pdo) is the pdo's COB-ID."""
        sdo = self.node.sdo
        used = {}
        for t in node_cfg.get("tpdo", []):
            used[int(t["pdo"])] = t
        for p in range(1, 5):
            com, mp = sdo[0x1800 + p - 1], sdo[0x1A00 + p - 1]
            if p not in used:
                com[1].raw = com[1].raw | 0x80000000
                continue
            t = used[p]
            od = self.node.object_dictionary
            mp[0].raw = 0
            objs = [int(x) for x in t["objects"]]
            for k, idx in enumerate(objs):
                bits = {2: 8, 3: 16, 4: 32, 5: 8, 6: 16, 7: 32}[od[idx].data_type]
                mp[k + 1].raw = idx << 16 | bits
            mp[0].raw = len(objs)
            com[2].raw = 1 if t.get("transmission", "sync") == "sync" else 255
            com[1].raw = cob_of(p)
        sdo[0x1017].raw = int(node_cfg.get("heartbeat_ms", 0))
        self.pdos = None

    # -- power
    def power_on(self):
        self.powered = True
        self.status_sent = None
        self.node.nmt._state = 0
        self.bus.send(0x700 + self.id, [0x00])          # boot-up
        self.node.nmt._state = 127                      # pre-operational
        self.start_heartbeat(self.node.sdo[0x1017].raw)

    def power_off(self):
        self.powered = False
        self.stop_heartbeat()

    def start_heartbeat(self, ms):
        """(Re)starts the producer heartbeat: at power-on and when 0x1017 is written."""
        self.stop_heartbeat()
        if ms:
            self.hb = Periodic(ms / 1000.0, self.heartbeat)

    def stop_heartbeat(self):
        if self.hb:
            self.hb.stop()
            self.hb = None

    def heartbeat(self):
        if self.powered:
            self.bus.send(0x700 + self.id, [self.node.nmt._state])

    def emcy(self, code, register):
        """An EMCY (CiA 301: error code little-endian, error register, 5 bytes)."""
        if self.powered:
            self.bus.send(0x80 + self.id, struct.pack("<HB5x", code, register))

    # -- process data
    def value(self, index):
        g = self.gear
        if index == 0x6064:     # position actual value, increments
            return int(round(self.q * g * self.cpr / (2 * math.pi)))
        if index == 0x606C:     # velocity actual value, increments / s
            return int(round(self.qd * g * self.cpr / (2 * math.pi)))
        if index == 0x6044:     # vl velocity actual value, motor rpm
            return int(round(self.qd * g * 60 / (2 * math.pi)))
        if index == 0x6077:     # torque actual value, per mille of the rated torque
            return int(round(self.tau / g / (self.rated * 1e-3) * 1000))
        if index == 0x6041:
            return self.STATUS_ENABLED | (self.STATUS_FAULT if self.fault else 0)
        return 0

    def pdo(self, p):
        """(cob_id, transmission type, [(index, bits)]) of TPDO p as the OD now says."""
        com, mp = self.node.sdo[0x1800 + p - 1], self.node.sdo[0x1A00 + p - 1]
        cob = com[1].raw
        entries = []
        for k in range(1, mp[0].raw + 1):
            e = mp[k].raw
            entries.append((e >> 16, e & 0xFF))
        return cob, com[2].raw, entries

    def pack(self, entries):
        out = 0
        bit = 0
        for index, bits in entries:
            out |= (self.value(index) & ((1 << bits) - 1)) << bit
            bit += bits
        return out.to_bytes((bit + 7) // 8, "little")

    def on_write(self, index, subindex, od, data):
        if 0x1800 <= index <= 0x1A03:
            self.pdos = None

    def on_sync(self, can_id, data, timestamp):
        if not self.powered or self.node.nmt._state != 5:
            return
        self.syncs += 1
        if self.pdos is None:
            self.pdos = [self.pdo(p) for p in range(1, 5)]
        for cob, tt, entries in self.pdos:
            if cob & 0x80000000 or not entries:
                continue
            if 1 <= tt <= 240:
                self.bus.send(cob & 0x7FF, self.pack(entries))
            elif tt >= 254 and any(i == 0x6041 for i, _ in entries):
                # Event-driven: the statusword when it changes.
                s = self.value(0x6041)
                if s != self.status_sent:
                    self.status_sent = s
                    self.bus.send(cob & 0x7FF, self.pack(entries))
        self.last = (self.q, self.qd, self.tau)


class AtiFt:
    """ATI CAN OEM board, base id `base`: answers read-gage requests."""

    def __init__(self, bus, calibration_inv, base=0x7F, noise=2):
        self.bus, self.base = bus, base
        self.cinv = calibration_inv      # gages per wrench (6x6, rows gages)
        self.w = [0.0] * 6
        self.status = 0
        self.noise = noise
        self.powered = False
        self.last = None
        self.answers = 0
        bus.net.subscribe(base << 4, self.on_request)

    def power_on(self):
        self.powered = True

    def power_off(self):
        self.powered = False

    def gages(self):
        g = []
        for r in range(6):
            v = sum(self.cinv[r][k] * self.w[k] for k in range(6)) + random.randint(-self.noise, self.noise)
            g.append(max(-32768, min(32767, int(round(v)))))
        return g

    def on_request(self, can_id, data, timestamp):
        if not self.powered or len(data) != 0:
            return   # (its own answers on this id carry data)
        g = self.gages()
        self.bus.send(self.base << 4, struct.pack(">Hhhh", self.status, g[0], g[2], g[4]))
        self.bus.send(self.base << 4 | 1, struct.pack(">hhh", g[1], g[3], g[5]))
        self.last = list(g)
        self.answers += 1


class Rft:
    """Robotous RFT: streams at `rate_hz` once started."""

    def __init__(self, bus, rate_hz, cmd_id=0x64, out_ids=(0x01, 0x02)):
        self.bus, self.rate, self.out = bus, rate_hz, out_ids
        self.w = [0.0] * 6
        self.overload = 0
        self.powered = False
        self.streaming = None
        self.last = None
        self.starts = 0
        bus.net.subscribe(cmd_id, self.on_command)

    def power_on(self):
        self.powered = True      # and silent: the start is not kept

    def power_off(self):
        self.powered = False
        if self.streaming:
            self.streaming.stop()
            self.streaming = None

    def on_command(self, can_id, data, timestamp):
        if not self.powered or not data:
            return
        if data[0] == 0x0B and not self.streaming:
            self.starts += 1
            self.streaming = Periodic(1.0 / self.rate, self.sample)
        elif data[0] == 0x0C and self.streaming:
            self.streaming.stop()
            self.streaming = None

    def sample(self):
        if not self.powered:
            return
        f = [max(-32768, min(32767, int(round(self.w[k] * 50)))) for k in range(3)]
        t = [max(-32768, min(32767, int(round(self.w[3 + k] * 2000)))) for k in range(3)]
        # Noise of a count keeps the gauges from looking frozen.
        f = [x + random.choice((-1, 0, 1)) for x in f]
        pkt = struct.pack(">B3h3hB2x", 0x0B, *f, *t, self.overload)
        self.bus.send(self.out[0], pkt[:8])
        self.bus.send(self.out[1], pkt[8:])
        self.last = [x / 50 for x in f] + [x / 2000 for x in t]


class ODriveAxis:
    """ODrive CANSimple axis `node` (ids node << 5 | command): estimates at
    `rate_hz`, heartbeat at `hb_hz`; motor side behind `gear`."""

    ENCODER, TORQUES, HEARTBEAT = 0x09, 0x1C, 0x01

    def __init__(self, bus, node, gear, rate_hz, hb_hz=10):
        self.bus, self.node, self.gear = bus, node, gear
        self.rate, self.hb_hz = rate_hz, hb_hz
        self.q = self.qd = self.tau = 0.0
        self.error = 0
        self.powered = False
        self.tasks = []
        self.last = None

    def power_on(self):
        self.powered = True
        self.tasks = [Periodic(1.0 / self.rate, self.estimates), Periodic(1.0 / self.hb_hz, self.heartbeat)]

    def power_off(self):
        self.powered = False
        for t in self.tasks:
            t.stop()
        self.tasks = []

    def estimates(self):
        if not self.powered:
            return
        g = self.gear
        pos, vel = self.q * g / (2 * math.pi), self.qd * g / (2 * math.pi)   # motor rev, rev/s
        tq = self.tau / g
        self.bus.send(self.node << 5 | self.ENCODER, struct.pack("<ff", pos, vel))
        self.bus.send(self.node << 5 | self.TORQUES, struct.pack("<ff", tq, tq))
        self.last = (self.q, self.qd, self.tau)

    def heartbeat(self):
        if self.powered:
            # Axis_Error (32 bits), Axis_State (8: closed loop control), procedure result, flags
            self.bus.send(self.node << 5 | self.HEARTBEAT, struct.pack("<IBBBx", self.error, 8, 0, 0))


def reboot(dev, off_s):
    """Power off for off_s seconds, then on (in a thread: returns at once)."""
    def go():
        dev.power_off()
        time.sleep(off_s)
        dev.power_on()
    t = threading.Thread(target=go, daemon=True)
    t.start()
    return t
