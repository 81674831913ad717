# contactd-canopen mapping of the CiA 402 drives on bus can0 of rig_cots
# (config/rig_cots.yaml): `make profiles` makes drives_can0.dbc and drives_can0.yaml
# from it; `contactd-canopen write drives_can0.canopen.yaml` writes it to the drives.
eds: ../profiles/cia402/e35.eds
bus: {name: can0, iface: vcan0, bitrate: 1000000, sync_hz: 1000, role: master}
max_age_us: 2500
nodes:
  - id: 1
    device: panda_joint1
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 100}
    velocity: {object: 0x6044, unit: rpm, gear: 100}
    torque: {object: 0x6077, gear: 100}
    status: {object: 0x6041, fault_bits: 0x0008}
  - id: 2
    device: panda_joint2
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 100}
    velocity: {object: 0x6044, unit: rpm, gear: 100}
    torque: {object: 0x6077, gear: 100}
    status: {object: 0x6041, fault_bits: 0x0008}
  - id: 3
    device: panda_joint3
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 100}
    velocity: {object: 0x6044, unit: rpm, gear: 100}
    torque: {object: 0x6077, gear: 100}
    status: {object: 0x6041, fault_bits: 0x0008}
  - id: 4
    device: panda_joint4
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 100}
    velocity: {object: 0x6044, unit: rpm, gear: 100}
    torque: {object: 0x6077, gear: 100}
    status: {object: 0x6041, fault_bits: 0x0008}
