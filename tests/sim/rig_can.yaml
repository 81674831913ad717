# How the simulator puts the rig's measurements on its CAN buses: which DBC
# signal carries which quantity, which interface each message goes to, and the
# F/T calibration matrices (config/rig-protocol.md is the definition; the
# values are copied from it). Gauges are written as g = round(C^-1 (w + b)) + g0,
# clamped to the 20-bit range.
dbc: ../../config/rig.dbc
# message: interface written into the candump log (the test bed's names)
buses: {BASE_HUB: vcan0, SHOULDER_HUB: vcan1, WRIST_HUB: vcan2, TOOL_HUB: vcan3}
# cycle counters, +1 per 125 us frame, wrapping at 255
counters: {BASE_HUB: BASE_SEQ, SHOULDER_HUB: SHOULDER_SEQ, WRIST_HUB: WRIST_SEQ, TOOL_HUB: TOOL_SEQ}
joints:
  panda_joint1: {message: BASE_HUB, pos: J1_POS, vel: J1_VEL, tau: J1_TAU}
  panda_joint2: {message: SHOULDER_HUB, pos: J2_POS, vel: J2_VEL, tau: J2_TAU}
  panda_joint3: {message: SHOULDER_HUB, pos: J3_POS, vel: J3_VEL, tau: J3_TAU}
  panda_joint4: {message: SHOULDER_HUB, pos: J4_POS, vel: J4_VEL, tau: J4_TAU}
  panda_joint5: {message: WRIST_HUB, pos: J5_POS, vel: J5_VEL, tau: J5_TAU}
  panda_joint6: {message: WRIST_HUB, pos: J6_POS, vel: J6_VEL, tau: J6_TAU}
  panda_joint7: {message: WRIST_HUB, pos: J7_POS, vel: J7_VEL, tau: J7_TAU}
ft:
  base_ft:
    message: BASE_HUB
    gauges: [BASE_FT_G0, BASE_FT_G1, BASE_FT_G2, BASE_FT_G3, BASE_FT_G4, BASE_FT_G5]
    zero: [0, 0, 0, 0, 0, 0]
    bias: [0, 0, 0, 0, 0, 0]
    calibration:
    - [0.00031564, -0.00232726, 0.000349196, -0.00205743, 0.000367191, 0.00425514]
    - [0.000448355, 0.0032268, 0.000379586, -0.00350613, 0.000475302, 0.000325547]
    - [0.00771746, -0.000481999, 0.00765609, -0.000949704, 0.00760064, 0.000901323]
    - [0.000386455, -2.34563e-05, 0.000386248, 7.52344e-05, -0.000842532, -1.36883e-05]
    - [-0.000819518, 0.000105751, 0.000623798, -4.04528e-05, -0.000122095, -6.40115e-06]
    - [1.33722e-05, 0.000731018, 2.92688e-05, 0.000753081, 3.68016e-05, 0.000739266]
  ui_ft:
    message: TOOL_HUB
    gauges: [UI_FT_G0, UI_FT_G1, UI_FT_G2, UI_FT_G3, UI_FT_G4, UI_FT_G5]
    zero: [0, 0, 0, 0, 0, 0]
    bias: [0, 0, 0, 0, 0, 0]
    calibration:
    - [5.51355e-05, -0.000292491, 4.18747e-05, -0.000281045, 4.7336e-05, 0.000582843]
    - [7.32867e-05, 0.000533314, 7.48311e-05, -0.000587032, 7.18059e-05, 5.51455e-05]
    - [0.000442769, 6.11108e-05, 0.000450033, -2.21764e-05, 0.000450876, -2.54815e-05]
    - [2.94689e-05, 2.18046e-05, 2.77738e-05, -1.14259e-05, -5.37172e-05, -1.37244e-05]
    - [-4.80448e-05, -1.31412e-06, 4.85146e-05, -7.13467e-07, 1.78786e-07, 5.6383e-06]
    - [1.21235e-06, 4.8459e-05, 2.41255e-06, 5.19684e-05, 1.84359e-06, 4.83655e-05]
  ee_ft:
    message: TOOL_HUB
    gauges: [EE_FT_G0, EE_FT_G1, EE_FT_G2, EE_FT_G3, EE_FT_G4, EE_FT_G5]
    zero: [0, 0, 0, 0, 0, 0]
    bias: [0, 0, 0, 0, 0, 0]
    calibration:
    - [3.41659e-05, -0.000424177, 2.48406e-05, -0.000436559, 2.45002e-05, 0.000863329]
    - [-0.000372691, 0.00101364, -0.000345317, -0.000956856, -0.000392539, -5.79803e-05]
    - [0.0023988, -0.000831849, 0.00242917, 0.00101024, 0.00256745, -0.000203396]
    - [6.59977e-05, -2.41079e-05, 6.27228e-05, 6.7928e-06, -6.04281e-05, 1.7113e-05]
    - [-5.08683e-05, -1.27666e-05, 9.28095e-05, 4.09418e-06, 2.13127e-05, 4.76273e-06]
    - [2.45576e-05, 6.64417e-05, 2.40103e-05, 7.39122e-05, 2.59864e-05, 8.23615e-05]
