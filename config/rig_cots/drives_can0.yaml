# Made by contactd-canopen from e35.eds: the bus and the joints of
# its CANopen nodes, to merge into the daemon's configuration (docs/devices.md).
dbc: drives_can0.dbc
buses:
- name: can0
  iface: vcan0
  bitrate: 1000000
  messages:
    N1_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N1_TPDO2: {rate_hz: 100.0}
    N2_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N2_TPDO2: {rate_hz: 100.0}
    N3_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N3_TPDO2: {rate_hz: 100.0}
    N4_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N4_TPDO2: {rate_hz: 100.0}
  canopen:
    role: master
    nodes:
    - {id: 1, device: panda_joint1, heartbeat_ms: 100}
    - {id: 2, device: panda_joint2, heartbeat_ms: 100}
    - {id: 3, device: panda_joint3, heartbeat_ms: 100}
    - {id: 4, device: panda_joint4, heartbeat_ms: 100}
devices:
  joints:
  - {name: panda_joint1, position: N1_TPDO1.N1_POSITION_ACTUAL_VALUE, velocity: N1_TPDO1.N1_VL_VELOCITY_ACTUAL_VALUE,
    torque: N1_TPDO1.N1_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N1_TPDO2.N1_STATUSWORD, fault_bits: 8}
  - {name: panda_joint2, position: N2_TPDO1.N2_POSITION_ACTUAL_VALUE, velocity: N2_TPDO1.N2_VL_VELOCITY_ACTUAL_VALUE,
    torque: N2_TPDO1.N2_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N2_TPDO2.N2_STATUSWORD, fault_bits: 8}
  - {name: panda_joint3, position: N3_TPDO1.N3_POSITION_ACTUAL_VALUE, velocity: N3_TPDO1.N3_VL_VELOCITY_ACTUAL_VALUE,
    torque: N3_TPDO1.N3_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N3_TPDO2.N3_STATUSWORD, fault_bits: 8}
  - {name: panda_joint4, position: N4_TPDO1.N4_POSITION_ACTUAL_VALUE, velocity: N4_TPDO1.N4_VL_VELOCITY_ACTUAL_VALUE,
    torque: N4_TPDO1.N4_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N4_TPDO2.N4_STATUSWORD, fault_bits: 8}
