# contactd-canopen mapping of the CiA 402 drives on bus can1 of rig_cots
# (config/rig_cots.yaml): `make profiles` makes drives_can1.dbc and drives_can1.yaml
# from it; `contactd-canopen write drives_can1.canopen.yaml` writes it to the drives.
eds: ../profiles/cia402/e35.eds
bus: {name: can1, iface: vcan1, bitrate: 1000000, sync_hz: 1000, role: master}
max_age_us: 2500
nodes:
  - id: 5
    device: panda_joint5
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 50}
    velocity: {object: 0x6044, unit: rpm, gear: 50}
    torque: {object: 0x6077, gear: 50}
    status: {object: 0x6041, fault_bits: 0x0008}
  - id: 6
    device: panda_joint6
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 50}
    velocity: {object: 0x6044, unit: rpm, gear: 50}
    torque: {object: 0x6077, gear: 50}
    status: {object: 0x6041, fault_bits: 0x0008}
  - id: 7
    device: panda_joint7
    heartbeat_ms: 100
    tpdo:
      - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
      - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
    position: {object: 0x6064, counts_per_rev: 524288, gear: 50}
    velocity: {object: 0x6044, unit: rpm, gear: 50}
    torque: {object: 0x6077, gear: 50}
    status: {object: 0x6041, fault_bits: 0x0008}
