# contactd-canopen mapping of one CiA 402 drive (tools/canopen/contactd_canopen.py):
# from the drive's EDS (e35.eds, the CiA 402 drive python-canopen ships) and this
# file come cia402.dbc and cia402.yaml (`make profiles` regenerates them), and
# `contactd-canopen write` puts the same mapping into the drive over SDO.
eds: e35.eds
bus: {name: can0, iface: can0, bitrate: 1000000, sync_hz: 1000, role: master}
max_age_us: 2500
nodes:
  - id: 1
    device: joint1
    heartbeat_ms: 100
    tpdo:
      # Every SYNC: position (increments), velocity (vl velocity actual, rpm at the
      # motor: 16 bits, so that one 8-byte frame carries the sample), torque (per
      # mille of the motor's rated torque).
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      # On change: the statusword (its fault bit), at most every 10 ms.
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 100}
    velocity: {object: 0x6044, unit: rpm, gear: 100}
    torque: {object: 0x6077, gear: 100}          # rated torque: the EDS's 0x6076
    status: {object: 0x6041, fault_bits: 0x0008}  # statusword bit 3: fault
