# Made by contactd-canopen from e35.eds: the bus and the joints of
# its CANopen nodes, to merge into the daemon's configuration (docs/devices.md).
dbc: drives_can1.dbc
buses:
- name: can1
  iface: vcan1
  bitrate: 1000000
  messages:
    N5_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N5_TPDO2: {rate_hz: 100.0}
    N6_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N6_TPDO2: {rate_hz: 100.0}
    N7_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N7_TPDO2: {rate_hz: 100.0}
  canopen:
    role: master
    nodes:
    - {id: 5, device: panda_joint5, heartbeat_ms: 100}
    - {id: 6, device: panda_joint6, heartbeat_ms: 100}
    - {id: 7, device: panda_joint7, heartbeat_ms: 100}
devices:
  joints:
  - {name: panda_joint5, position: N5_TPDO1.N5_POSITION_ACTUAL_VALUE, velocity: N5_TPDO1.N5_VL_VELOCITY_ACTUAL_VALUE,
    torque: N5_TPDO1.N5_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N5_TPDO2.N5_STATUSWORD, fault_bits: 8}
  - {name: panda_joint6, position: N6_TPDO1.N6_POSITION_ACTUAL_VALUE, velocity: N6_TPDO1.N6_VL_VELOCITY_ACTUAL_VALUE,
    torque: N6_TPDO1.N6_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N6_TPDO2.N6_STATUSWORD, fault_bits: 8}
  - {name: panda_joint7, position: N7_TPDO1.N7_POSITION_ACTUAL_VALUE, velocity: N7_TPDO1.N7_VL_VELOCITY_ACTUAL_VALUE,
    torque: N7_TPDO1.N7_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N7_TPDO2.N7_STATUSWORD, fault_bits: 8}
