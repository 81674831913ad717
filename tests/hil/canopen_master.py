#!/usr/bin/env python3
"""Another process running rig_cots's buses (tests/hil/daemon_devices.py
passive): the NMT master of the drives (start at start-up and at each
boot-up, and whenever a node says it is pre-operational) and the SYNC producer at RATE Hz, polling the ATI every other SYNC
and starting the RFT (again when it falls silent) -- what a robot's motion
controller would do while contactd only listens.

  canopen_master.py RATE
"""
import signal
import struct
import sys
import threading
import time

import can

RATE = float(sys.argv[1]) if len(sys.argv) > 1 else 100.0
NODES = {"vcan0": [1, 2, 3, 4], "vcan1": [5, 6, 7]}
stop = threading.Event()
signal.signal(signal.SIGTERM, lambda *a: stop.set())
buses = {i: can.Bus(interface="socketcan", channel=i) for i in NODES}
counts = {"sync": 0, "nmt": 0, "ati": 0, "rft": 0}
last_rft = [time.monotonic()]


def nmt_start(bus, node):
    bus.send(can.Message(arbitration_id=0, data=[0x01, node], is_extended_id=False))
    counts["nmt"] += 1


def listen(iface):
    bus = buses[iface]
    while not stop.is_set():
        m = bus.recv(0.1)
        if m is None:
            continue
        # A node that booted, or says it is pre-operational: start it.
        if 0x701 <= m.arbitration_id <= 0x77F and m.data and m.data[0] in (0x00, 0x7F):
            nmt_start(bus, m.arbitration_id - 0x700)
        if m.arbitration_id in (0x01, 0x02):
            last_rft[0] = time.monotonic()


for i in NODES:
    threading.Thread(target=listen, args=(i,), daemon=True).start()
for i, nodes in NODES.items():
    for n in nodes:
        nmt_start(buses[i], n)
buses["vcan1"].send(can.Message(arbitration_id=0x64, data=[0x0B] + [0] * 7, is_extended_id=False))
counts["rft"] += 1
t = time.monotonic()
k = 0
while not stop.is_set():
    t += 1.0 / RATE
    d = t - time.monotonic()
    if d > 0:
        stop.wait(d)
    elif d < -0.5:
        t = time.monotonic()
    for b in buses.values():
        b.send(can.Message(arbitration_id=0x80, data=[], is_extended_id=False))
    counts["sync"] += 1
    if k % 2 == 0:
        buses["vcan0"].send(can.Message(arbitration_id=0x7F0, data=[], is_extended_id=False))
        counts["ati"] += 1
    if time.monotonic() - last_rft[0] > 0.3:
        buses["vcan1"].send(can.Message(arbitration_id=0x64, data=[0x0B] + [0] * 7, is_extended_id=False))
        counts["rft"] += 1
        last_rft[0] = time.monotonic()
    k += 1
print("master sent: %d SYNC per bus, %d NMT starts, %d ATI requests, %d RFT starts" %
      (counts["sync"], counts["nmt"], counts["ati"], counts["rft"]))
for b in buses.values():
    b.shutdown()
