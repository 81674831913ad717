# Made by contactd-canopen from e35.eds: the bus and the joints of
# its CANopen nodes, to merge into the daemon's configuration (docs/devices.md).
dbc: cia402.dbc
buses:
- name: can0
  iface: can0
  bitrate: 1000000
  messages:
    N1_TPDO1: {rate_hz: 1000.0, on_sync: true}
    N1_TPDO2: {rate_hz: 100.0}
  canopen:
    role: master
    nodes:
    - {id: 1, device: joint1, heartbeat_ms: 100}
devices:
  joints:
  - {name: joint1, position: N1_TPDO1.N1_POSITION_ACTUAL_VALUE, velocity: N1_TPDO1.N1_VL_VELOCITY_ACTUAL_VALUE,
    torque: N1_TPDO1.N1_TORQUE_ACTUAL_VALUE, max_age_us: 2500, status: N1_TPDO2.N1_STATUSWORD, fault_bits: 8}
