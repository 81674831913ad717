# rig_cots: the reference rig's arm (config/rig.urdf) on devices one can buy,
# at the rates they give. Sections by owner as in config/rig.yaml, whose
# comments explain the core's keys; the differences are commented here.

model:
  # URDF, relative to this file's directory unless absolute.
  urdf: rig.urdf
  # Actuated joints, in the order of every joint vector (q, qd, tau, residuals).
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4,
           panda_joint5, panda_joint6, panda_joint7]
  # Every other movable URDF joint must be locked here at a fixed value (m or rad).
  locked: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}
  # Gravity in the base (root link) frame, m/s^2.
  gravity: [0, 0, -9.81]
  # Sensors: each is a fixed URDF joint; its frame is the joint's frame.
  #   kind: ft6 (6-axis force/torque) | torque1 (1-axis, needs axis: [x,y,z])
  #   reports: tool_on_sensor (wrench the distal side applies to the sensor, the
  #            usual F/T convention) | sensor_on_tool
  #   rotation_rpy: device frame in the sensor-joint frame (roll, pitch, yaw, rad)
  sensors:
    # An ATI F/T under the base, a Robotous RFT at the flange (its frame turned
    # as the reference rig's flange sensor). Not the other way round: the
    # RFT's CAN scale (torque / 2000 in 16 bits) ends at 16.4 N m, and the
    # arm's own weight puts tens of N m on a base sensor (docs/devices.md).
    - name: base_ft
      joint: base_ft_joint
      kind: ft6
      reports: tool_on_sensor
      rotation_rpy: [0, 0, 0]
    - name: ee_ft
      joint: ee_ft_joint
      kind: ft6
      reports: tool_on_sensor
      rotation_rpy: [0, 0, 1.5707963267948966]

observer:
  # Nominal step rate, Hz: the drives' SYNC, 1 kHz (classic CAN at 1 Mbit/s
  # carries one sample of each drive per millisecond; docs/devices.md).
  rate_hz: 1000
  # extended | classical | baseline
  mode: extended
  # Identification gains K, 1/s (residual bandwidth K/(2*pi) Hz): the residuals
  # that are published, localized and checked against the joints. Keep every
  # sensor of one tree at the same gain (a segment's wrench is the difference
  # of its sensor's residual and its children's; filters of different
  # bandwidth leave a transient in it at every contact change), and the
  # joints at the sensors' gain too: the joint check compares joint residuals
  # with the located wrenches, and that needs one bandwidth.
  gain_joints: 50
  gain_sensors: 50
  # Detection gain, 1/s, every coordinate: the fast residuals contact
  # detection runs on. At a 1 kHz step the gain is at most the rate; half of
  # it keeps the detection residual from following every sample's noise.
  detect_gain: 500
  # The drives report their own velocity estimate, sampled at the SYNC: the
  # detection path has no joint-module velocity filter to follow.
  velocity_filter: {type: none}
  # zoh: the joint torques are held from their tick to the next (the actuation
  # of a current-controlled drive, and of the simulator): the update is exact
  # for held inputs, stable for every gain (core/observer.cpp). trapezoid: every
  # input a sample of a smooth signal (link-side torque sensors).
  discretization: zoh

# Contact isolation, detection and localization (core/contact_config.h).
# Detection per segment (segment = sensor name) on the detection residuals:
# x = max(|f|/force_on, |m|/moment_on), m about the segment's sensor origin;
# the CUSUM g = max(0, g + min(x, 1 + cusum_step) - 1) detects at g >= cusum_h
# (one tick adds at most cusum_step, so no single tick detects); both below
# their off levels for off_ticks ticks releases. The reported wrench and point
# come from the identification residuals once they carry settle_fraction of
# the detection residuals' force (flag SETTLING before). Localization needs
# |f| >= min_force and |m·f/|f|| <= moment_tol (else no single pure force).
# The levels below are contactd-tune's proposal (docs/tuning.md) from ten
# minutes of simulated free motion with the realistic noise profile, rounded
# up; noise_force/noise_moment and joints: the joint check's tolerances.
contact:
  defaults:
    force_on: 8.0        # N
    force_off: 5.0
    moment_on: 2.0       # N·m about the sensor origin
    moment_off: 1.2
    detector: cusum
    cusum_h: 0.5
    cusum_step: 0.3
    on_ticks: 2          # (detector: debounce only)
    off_ticks: 10        # 10 ms
    min_force: 3.0       # N
    moment_tol: 0.5      # N·m
    settle_fraction: 0.9
  segments:
    # The reference rig's levels to start from; contactd-tune on this rig's
    # free motion (docs/tuning.md) gives its own (see docs/devices.md, rig_cots).
    base_ft: {force_on: 8.0, force_off: 4.8, moment_on: 4.0, moment_off: 2.4, moment_tol: 1.0,
              noise_force: 6.7, noise_moment: 2.0}
    ee_ft: {force_on: 5.0, force_off: 3.0, moment_on: 0.8, moment_off: 0.48, noise_force: 1.8, noise_moment: 0.2}
  joints:                # joint residuals' free-motion level (noise + model error), N·m:
    default: 2.0         # the joint check's tolerance (tune, seed 602: 1.05-1.38; another draw
                         # of the model error, seed 601, reaches 1.84 on joint 2)
  graze_chord: 0.002     # m: a shorter chord through the geometry flags GRAZING
  probe_offset: 0.001    # m: the line is re-tried shifted sideways by this much;
  probe_spread: 0.005    # m: if its entry then moves more (or it misses): GRAZING
  ccd_tolerance: 1.0e-5  # m: libccd bisection bracket
  engine: auto           # closed form for primitives, libccd for meshes

# Payloads (a grasped part, a tool changed at run time): a rigid body on one
# link, in the dynamics exactly as a link's own inertial, so the sensors
# expect its weight and only unexpected forces remain as residuals. Changed
# at run time by set_payload / identify_payload / clear_payload (commands:,
# docs/supervisor.md), prepared outside the real-time thread, swapped at a
# tick boundary without a jump in any residual.
payloads:
  link: panda_hand_tcp   # where a payload goes unless a preset names another
                         # (default: the last link of the tool segment)
  max_mass: 3.0          # kg: the Panda's rated payload; presets, set_payload and
                         # identify_payload above it are refused
  max_com_radius: 0.2    # m: centre of mass at most this far from the link's origin
  active: none           # preset in the model at start-up (none: no payload)
  # Presets: mass kg, centre of mass m and inertia about it kg m^2
  # [ixx, ixy, ixz, iyy, iyz, izz] in the link's frame (default 0: a point mass).
  presets:
    # The grasp scenario's part: an aluminium block 100 x 80 x 90 mm held
    # 25 mm beyond the TCP (tests/scenarios/grasp.yaml).
    - {name: part_2kg, mass: 2.0, com: [0, 0, 0.025],
       inertia: [0.002417, 0, 0, 0.003017, 0, 0.002733]}
    - {name: part_500g, mass: 0.5, com: [0, 0, 0.02]}

# ---------------------------------------------------------------------------
# Daemon sections: the reference arm built from devices one can buy
# (docs/devices.md, "rig_cots"): seven CiA 402 drives on two classic CAN buses
# at 1 Mbit/s, contactd their NMT master and SYNC producer at 1 kHz; an ATI
# F/T (CAN OEM board) under the base on can0, a Robotous RFT at the flange on
# can1. The drives' part (messages, canopen:, joints) is what contactd-canopen
# made from their EDS and rig_cots/drives_can*.canopen.yaml.

dbc: [rig_cots/drives_can0.dbc, rig_cots/drives_can1.dbc, profiles/ati_ft_can/ati_ft_can.dbc,
      profiles/robotous_rft/robotous_rft.dbc]

buses:
  # can0: SYNC, drives 1-4 (one 8-byte TPDO each per SYNC), the base's ATI
  # polled every other millisecond (the request and its two answer frames).
  - name: can0
    iface: vcan0
    bitrate: 1000000
    messages:
      N1_TPDO1: {rate_hz: 1000, on_sync: true}
      N1_TPDO2: 100
      N2_TPDO1: {rate_hz: 1000, on_sync: true}
      N2_TPDO2: 100
      N3_TPDO1: {rate_hz: 1000, on_sync: true}
      N3_TPDO2: 100
      N4_TPDO1: {rate_hz: 1000, on_sync: true}
      N4_TPDO2: 100
      ATI_FT_GAGES_A: 500
      ATI_FT_GAGES_B: 500
    canopen:
      role: master
      nodes:
        - {id: 1, device: panda_joint1, heartbeat_ms: 100}
        - {id: 2, device: panda_joint2, heartbeat_ms: 100}
        - {id: 3, device: panda_joint3, heartbeat_ms: 100}
        - {id: 4, device: panda_joint4, heartbeat_ms: 100}
    transmit:
      # Read gage data (opcode 0 to base 0x7F): the board answers with two frames.
      - {name: ati_poll, id: 0x7F0, data: [], every_ticks: 2}
  # can1: SYNC, drives 5-7, the flange's RFT streaming its 16-byte packet in
  # two frames at 1 kHz.
  - name: can1
    iface: vcan1
    bitrate: 1000000
    messages:
      N5_TPDO1: {rate_hz: 1000, on_sync: true}
      N5_TPDO2: 100
      N6_TPDO1: {rate_hz: 1000, on_sync: true}
      N6_TPDO2: 100
      N7_TPDO1: {rate_hz: 1000, on_sync: true}
      N7_TPDO2: 100
      RFT_OUT_1: 1000
      RFT_OUT_2: 1000
    packets:
      - {message: RFT_FT_PACKET, parts: [RFT_OUT_1, RFT_OUT_2], header: [0x0B]}
    canopen:
      role: master
      nodes:
        - {id: 5, device: panda_joint5, heartbeat_ms: 100}
        - {id: 6, device: panda_joint6, heartbeat_ms: 100}
        - {id: 7, device: panda_joint7, heartbeat_ms: 100}
    transmit:
      # The RFT streams only after its start command, which it forgets when
      # powered off: at start, and whenever it falls silent (every 100 ms
      # while it stays so).
      - {name: rft_start, id: 0x64, data: [0x0B, 0, 0, 0, 0, 0, 0, 0], when: [start, reopen, silence],
         device: ee_ft, retry_ms: 100}

# Devices. Every sample is held until the next one with its age (the loop runs
# at the SYNC, 1 kHz; the ATI gives one sample per 2 ms): max_age_us 2500 is
# two SYNC periods and a half for the drives and the RFT, 4500 for the ATI.
devices:
  joints:
    - {name: panda_joint1, position: N1_TPDO1.N1_POSITION_ACTUAL_VALUE,
       velocity: N1_TPDO1.N1_VL_VELOCITY_ACTUAL_VALUE, torque: N1_TPDO1.N1_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N1_TPDO2.N1_STATUSWORD, fault_bits: 0x8}
    - {name: panda_joint2, position: N2_TPDO1.N2_POSITION_ACTUAL_VALUE,
       velocity: N2_TPDO1.N2_VL_VELOCITY_ACTUAL_VALUE, torque: N2_TPDO1.N2_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N2_TPDO2.N2_STATUSWORD, fault_bits: 0x8}
    - {name: panda_joint3, position: N3_TPDO1.N3_POSITION_ACTUAL_VALUE,
       velocity: N3_TPDO1.N3_VL_VELOCITY_ACTUAL_VALUE, torque: N3_TPDO1.N3_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N3_TPDO2.N3_STATUSWORD, fault_bits: 0x8}
    - {name: panda_joint4, position: N4_TPDO1.N4_POSITION_ACTUAL_VALUE,
       velocity: N4_TPDO1.N4_VL_VELOCITY_ACTUAL_VALUE, torque: N4_TPDO1.N4_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N4_TPDO2.N4_STATUSWORD, fault_bits: 0x8}
    - {name: panda_joint5, position: N5_TPDO1.N5_POSITION_ACTUAL_VALUE,
       velocity: N5_TPDO1.N5_VL_VELOCITY_ACTUAL_VALUE, torque: N5_TPDO1.N5_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N5_TPDO2.N5_STATUSWORD, fault_bits: 0x8}
    - {name: panda_joint6, position: N6_TPDO1.N6_POSITION_ACTUAL_VALUE,
       velocity: N6_TPDO1.N6_VL_VELOCITY_ACTUAL_VALUE, torque: N6_TPDO1.N6_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N6_TPDO2.N6_STATUSWORD, fault_bits: 0x8}
    - {name: panda_joint7, position: N7_TPDO1.N7_POSITION_ACTUAL_VALUE,
       velocity: N7_TPDO1.N7_VL_VELOCITY_ACTUAL_VALUE, torque: N7_TPDO1.N7_TORQUE_ACTUAL_VALUE,
       max_age_us: 2500, status: N7_TPDO2.N7_STATUSWORD, fault_bits: 0x8}
  ft:
    # The ATI sends raw 16-bit gages: its calibration matrix (the board's, read
    # with opcode 2) makes them a wrench. Gages 0, 2, 4 come in the first
    # answer frame with the status, 1, 3, 5 in the second.
    - name: base_ft
      gauges: [ATI_FT_GAGES_A.ATI_G0, ATI_FT_GAGES_B.ATI_G1, ATI_FT_GAGES_A.ATI_G2,
               ATI_FT_GAGES_B.ATI_G3, ATI_FT_GAGES_A.ATI_G4, ATI_FT_GAGES_B.ATI_G5]
      calibration:
        - [0.00505024, -0.0372362, 0.00558714, -0.0329189, 0.00587506, 0.0680822]
        - [0.00717368, 0.0516288, 0.00607338, -0.0560981, 0.00760483, 0.00520875]
        - [0.123479, -0.00771198, 0.122497, -0.0151953, 0.12161, 0.0144212]
        - [0.00618328, -0.000375301, 0.00617997, 0.00120375, -0.0134805, -0.000219013]
        - [-0.0131123, 0.00169202, 0.00998077, -0.000647245, -0.00195352, -0.000102418]
        - [0.000213955, 0.0116963, 0.000468301, 0.0120493, 0.000588826, 0.0118283]
      zero: [0, 0, 0, 0, 0, 0]
      bias: [0, 0, 0, 0, 0, 0]
      max_age_us: 4500
      status: ATI_FT_GAGES_A.ATI_STATUS
      fault_bits: 0x18FE
      saturation_margin: 30
      stuck_ms: 20
    # The RFT reports N and N m (its DBC scales the counts): the calibration is
    # the identity.
    - name: ee_ft
      gauges: [RFT_FT_PACKET.RFT_FX, RFT_FT_PACKET.RFT_FY, RFT_FT_PACKET.RFT_FZ,
               RFT_FT_PACKET.RFT_TX, RFT_FT_PACKET.RFT_TY, RFT_FT_PACKET.RFT_TZ]
      calibration:
        - [1, 0, 0, 0, 0, 0]
        - [0, 1, 0, 0, 0, 0]
        - [0, 0, 1, 0, 0, 0]
        - [0, 0, 0, 1, 0, 0]
        - [0, 0, 0, 0, 1, 0]
        - [0, 0, 0, 0, 0, 1]
      bias: [0, 0, 0, 0, 0, 0]
      max_age_us: 2500
      status: RFT_FT_PACKET.RFT_OVERLOAD
      fault_bits: 0x3F
      stuck_ms: 20

ft_bias:
  mode: config

# The loop steps the observer on each new set of drive samples (their SYNC is
# the time base, docs/devices.md "Rates slower than the tick").
rt:
  priority: 80
  timebase: samples

lcm:
  url: "udpm://239.255.76.67:7667?ttl=0"
  status_hz: 10

health:
  recover_ms: 3
  sensor_settle_ms: 100
  init_grace_ms: 200
  init_timeout_ms: 2000

commands:
  enabled: false
