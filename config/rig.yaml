# contactd reference rig configuration.
#
# Sections by owner: model:, observer:, contact: are read by the core
# (libcontactd_core, cd_model_load); the CAN/daemon sections (buses:, devices:,
# signals:, rt:, lcm:, health:, commands:) follow below and are read by the
# daemon. Each reader is strict inside its own sections and ignores the others.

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
    - name: base_ft
      joint: base_ft_joint
      kind: ft6
      reports: tool_on_sensor
      rotation_rpy: [0, 0, 0]
    - name: ui_ft
      joint: ui_ft_joint
      kind: ft6
      reports: tool_on_sensor
      rotation_rpy: [0, 0, 0]
    - name: ee_ft
      joint: ee_ft_joint
      kind: ft6
      reports: tool_on_sensor
      rotation_rpy: [0, 0, 1.5707963267948966]

observer:
  # Nominal step rate, Hz (the daemon's loop rate; cd_step uses the measured dt).
  rate_hz: 8000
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
  # detection runs on (computed on the same pass). contactd-tune's choice
  # (docs/tuning.md): a 20 N step is detected within about a millisecond.
  detect_gain: 1500
  # The joint modules' velocity filter (their velocity is the encoder count
  # difference through it): the detection path delays the measured torques
  # and wrenches through the same filter, so that a contact reaches every
  # detection residual with the same dynamics whether the F/T reading or the
  # momentum carries it (else the difference of two sensors' fast residuals,
  # a segment's wrench, rings at every contact change on another segment).
  velocity_filter: {type: butterworth2, cutoff_hz: 1000}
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
    off_ticks: 80        # 10 ms
    min_force: 3.0       # N
    moment_tol: 0.5      # N·m
    settle_fraction: 0.9
  segments:
    # contactd-tune on 10 min of free motion (tests/scenarios/free_motion_long,
    # seed 602; make paper's run is seed 601) at 1500/s for 0.01 false alarms
    # an hour: base 7.05 N / 3.20 N m, handle 2.87 N / 0.146 N m, tool
    # 3.82 N / 0.483 N m; rounded up.
    base_ft: {force_on: 8.0, force_off: 4.8, moment_on: 4.0, moment_off: 2.4, moment_tol: 1.0,
              noise_force: 6.7, noise_moment: 2.0}
    # The user-interface handle is touched lightly, on purpose.
    ui_ft: {force_on: 3.0, force_off: 1.8, moment_on: 0.2, moment_off: 0.12, moment_tol: 0.3,
            noise_force: 1.6, noise_moment: 0.07}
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
# Daemon sections (read by contactd, daemon/config.c). Layout and rates:
# config/rig-protocol.md. Signals are written MESSAGE.SIGNAL (config/rig.dbc).

# The DBC describing every bus, relative to this file.
dbc: rig.dbc

# CAN buses. `messages` are the DBC messages the bus carries (the kernel filter
# receives exactly these ids) with the bus's `rate_hz`, or a mapping NAME: rate_hz
# (or NAME: {rate_hz, id_mask, min_len, on_sync}); a bus may also list what contactd
# sends on it (transmit:), packets split over frames (packets:) and its CANopen
# network (canopen:): docs/devices.md, config/rig_cots.yaml. The reference rig's
# hubs need none of them: contactd sends nothing here;
# the start-up bus-load check uses them (warning above 80 %, refusal above 100 %
# unless force_load: true). bitrate/data_bitrate in bit/s.
buses:
  - {name: can0, iface: vcan0, fd: true, bitrate: 1000000, data_bitrate: 8000000,
     rate_hz: 8000, messages: [BASE_HUB]}
  - {name: can1, iface: vcan1, fd: true, bitrate: 1000000, data_bitrate: 8000000,
     rate_hz: 8000, messages: [SHOULDER_HUB]}
  - {name: can2, iface: vcan2, fd: true, bitrate: 1000000, data_bitrate: 8000000,
     rate_hz: 8000, messages: [WRIST_HUB]}
  - {name: can3, iface: vcan3, fd: true, bitrate: 1000000, data_bitrate: 8000000,
     rate_hz: 8000, messages: [TOOL_HUB]}

# Devices. Joint modules and F/T sensors are matched by name to model.joints and
# model.sensors. max_age_us (1..1000000): a sample older than this is stale
# (three cycles here; a warning above 10 ms).
# Data checks (docs/safety.md), each making the device invalid while it holds:
#   status + fault_bits  the status signal and its bits that mean a fault (the
#                        rig's hubs: bit k = device k of the frame, bit 7 = hub
#                        lost synchronisation; config/rig-protocol.md)
#   saturation           true (default): a value at the end of its signal's
#                        range is a saturated ADC; saturation_margin (raw counts,
#                        0..1e6, default 0) moves the limit inwards
#   stuck_ms             F/T: gauges identical this long are frozen (0..10000,
#                        default 20, 0 = off: a warning)
#   gauge_limit          F/T: a gauge (after zero) beyond this many counts is
#                        beyond the sensor's rated range (0..1e7, default 0 =
#                        off): a broken bridge or a drifted offset short of the
#                        rail. The rig's gains put a full-scale load on any
#                        one axis at most 245 290 counts (config/rig-protocol.md):
#                        375 000 is 1.5 times that, still 149 000 short of the rail
#   pv_tolerance         joint: |position - integral of velocity| over a memory
#                        of pv_window_ms (rad, 0..1, default 0.002; 1..1000 ms,
#                        default 10)
#   accel_limit          joint: a velocity departing from the last plausible
#                        one faster than this (rad/s^2, 0..1e6, default 2000,
#                        0 = off) is a glitch, caught at its first sample: the
#                        detection residuals would see it within a tick (needs
#                        the position message's rate under buses: counted in
#                        sender periods, never in receive stamps)
devices:
  joints:
    - {name: panda_joint1, position: BASE_HUB.J1_POS, velocity: BASE_HUB.J1_VEL,
       torque: BASE_HUB.J1_TAU, counter: BASE_HUB.BASE_SEQ, max_age_us: 375,
       status: BASE_HUB.BASE_STATUS, fault_bits: 0x81}
    - {name: panda_joint2, position: SHOULDER_HUB.J2_POS, velocity: SHOULDER_HUB.J2_VEL,
       torque: SHOULDER_HUB.J2_TAU, counter: SHOULDER_HUB.SHOULDER_SEQ, max_age_us: 375,
       status: SHOULDER_HUB.SHOULDER_STATUS, fault_bits: 0x81}
    - {name: panda_joint3, position: SHOULDER_HUB.J3_POS, velocity: SHOULDER_HUB.J3_VEL,
       torque: SHOULDER_HUB.J3_TAU, max_age_us: 375,
       status: SHOULDER_HUB.SHOULDER_STATUS, fault_bits: 0x82}
    - {name: panda_joint4, position: SHOULDER_HUB.J4_POS, velocity: SHOULDER_HUB.J4_VEL,
       torque: SHOULDER_HUB.J4_TAU, max_age_us: 375,
       status: SHOULDER_HUB.SHOULDER_STATUS, fault_bits: 0x84}
    - {name: panda_joint5, position: WRIST_HUB.J5_POS, velocity: WRIST_HUB.J5_VEL,
       torque: WRIST_HUB.J5_TAU, counter: WRIST_HUB.WRIST_SEQ, max_age_us: 375,
       status: WRIST_HUB.WRIST_STATUS, fault_bits: 0x81}
    - {name: panda_joint6, position: WRIST_HUB.J6_POS, velocity: WRIST_HUB.J6_VEL,
       torque: WRIST_HUB.J6_TAU, max_age_us: 375,
       status: WRIST_HUB.WRIST_STATUS, fault_bits: 0x82}
    - {name: panda_joint7, position: WRIST_HUB.J7_POS, velocity: WRIST_HUB.J7_VEL,
       torque: WRIST_HUB.J7_TAU, max_age_us: 375,
       status: WRIST_HUB.WRIST_STATUS, fault_bits: 0x84}
  # 6-axis F/T: w = calibration (gauges - zero) - bias, device frame and convention
  # (model.sensors[].reports / rotation_rpy are applied by the core). Rows Fx Fy Fz
  # Mx My Mz, columns the six gauges; N or N m per count.
  ft:
    - name: base_ft
      gauges: [BASE_HUB.BASE_FT_G0, BASE_HUB.BASE_FT_G1, BASE_HUB.BASE_FT_G2,
               BASE_HUB.BASE_FT_G3, BASE_HUB.BASE_FT_G4, BASE_HUB.BASE_FT_G5]
      counters: [BASE_HUB.BASE_SEQ]
      calibration:
        - [0.00031564, -0.00232726, 0.000349196, -0.00205743, 0.000367191, 0.00425514]
        - [0.000448355, 0.0032268, 0.000379586, -0.00350613, 0.000475302, 0.000325547]
        - [0.00771746, -0.000481999, 0.00765609, -0.000949704, 0.00760064, 0.000901323]
        - [0.000386455, -2.34563e-05, 0.000386248, 7.52344e-05, -0.000842532, -1.36883e-05]
        - [-0.000819518, 0.000105751, 0.000623798, -4.04528e-05, -0.000122095, -6.40115e-06]
        - [1.33722e-05, 0.000731018, 2.92688e-05, 0.000753081, 3.68016e-05, 0.000739266]
      zero: [0, 0, 0, 0, 0, 0]
      bias: [0, 0, 0, 0, 0, 0]
      max_age_us: 375
      status: BASE_HUB.BASE_STATUS
      fault_bits: 0x82
      saturation_margin: 500
      stuck_ms: 20
      gauge_limit: 375000
    - name: ui_ft
      gauges: [TOOL_HUB.UI_FT_G0, TOOL_HUB.UI_FT_G1, TOOL_HUB.UI_FT_G2,
               TOOL_HUB.UI_FT_G3, TOOL_HUB.UI_FT_G4, TOOL_HUB.UI_FT_G5]
      counters: [TOOL_HUB.TOOL_SEQ]
      calibration:
        - [5.51355e-05, -0.000292491, 4.18747e-05, -0.000281045, 4.7336e-05, 0.000582843]
        - [7.32867e-05, 0.000533314, 7.48311e-05, -0.000587032, 7.18059e-05, 5.51455e-05]
        - [0.000442769, 6.11108e-05, 0.000450033, -2.21764e-05, 0.000450876, -2.54815e-05]
        - [2.94689e-05, 2.18046e-05, 2.77738e-05, -1.14259e-05, -5.37172e-05, -1.37244e-05]
        - [-4.80448e-05, -1.31412e-06, 4.85146e-05, -7.13467e-07, 1.78786e-07, 5.6383e-06]
        - [1.21235e-06, 4.8459e-05, 2.41255e-06, 5.19684e-05, 1.84359e-06, 4.83655e-05]
      zero: [0, 0, 0, 0, 0, 0]
      bias: [0, 0, 0, 0, 0, 0]
      max_age_us: 375
      status: TOOL_HUB.TOOL_STATUS
      fault_bits: 0x82
      saturation_margin: 500
      stuck_ms: 20
      gauge_limit: 375000
    - name: ee_ft
      gauges: [TOOL_HUB.EE_FT_G0, TOOL_HUB.EE_FT_G1, TOOL_HUB.EE_FT_G2,
               TOOL_HUB.EE_FT_G3, TOOL_HUB.EE_FT_G4, TOOL_HUB.EE_FT_G5]
      counters: [TOOL_HUB.TOOL_SEQ]
      calibration:
        - [3.41659e-05, -0.000424177, 2.48406e-05, -0.000436559, 2.45002e-05, 0.000863329]
        - [-0.000372691, 0.00101364, -0.000345317, -0.000956856, -0.000392539, -5.79803e-05]
        - [0.0023988, -0.000831849, 0.00242917, 0.00101024, 0.00256745, -0.000203396]
        - [6.59977e-05, -2.41079e-05, 6.27228e-05, 6.7928e-06, -6.04281e-05, 1.7113e-05]
        - [-5.08683e-05, -1.27666e-05, 9.28095e-05, 4.09418e-06, 2.13127e-05, 4.76273e-06]
        - [2.45576e-05, 6.64417e-05, 2.40103e-05, 7.39122e-05, 2.59864e-05, 8.23615e-05]
      zero: [0, 0, 0, 0, 0, 0]
      bias: [0, 0, 0, 0, 0, 0]
      max_age_us: 375
      status: TOOL_HUB.TOOL_STATUS
      fault_bits: 0x81
      saturation_margin: 500
      stuck_ms: 20
      gauge_limit: 375000

# F/T bias at start-up: config (devices.ft[].bias, required for every sensor),
# auto (measured while the robot is at rest -- |qd| < max_qd for duration_ms -- as
# mean reading minus the model's predicted load; refused while a joint residual
# suggests contact), or none. The source is reported in every status message.
# The reference rig's simulated sensors carry no bias, so it uses config zeros.
ft_bias:
  mode: config
  duration_ms: 200
  max_qd: 0.01

# Real-time loop. The rate is observer.rate_hz. Without permission for SCHED_FIFO
# or mlockall the daemon warns and continues, unless require: true.
rt:
  priority: 80         # SCHED_FIFO 1..99 (0: no real-time scheduling)
  cpu: -1              # CPU to pin the loop to (-1: no pinning)
  require: false
  lock_memory: true
  prefault_stack_kb: 256
  ring_capacity: 4096  # records between the loop and the LCM thread (power of two)
  max_frames_per_tick: 64
  timebase: loop       # loop: step every tick | samples: step on new joint samples,
                       # dt their sampling interval (devices slower than the tick; docs/devices.md)
                       # | counters: as samples, dt from the joints' frame counters
                       # (frames that arrive in bursts or late; docs/devices.md)

# LCM. ttl=0 and a group routed to loopback: reachable from this host only.
# The daemon refuses a ttl above 0, or a group routed to another interface,
# unless network: true opens it deliberately (docs/safety.md, "Exposure").
lcm:
  url: "udpm://239.255.76.67:7667?ttl=0"
  network: false
  # Signed outputs (docs/safety.md): contacts, status, events and acks carry an
  # Ed25519 signature that supervisors check with the public key. Make a pair
  # with `contactd-keygen FILE` (FILE readable by the service user only):
  # sign_key: /etc/contactd/output.key
  # public_key: /etc/contactd/output.key.pub
  channels: {residual: CONTACTD_RESIDUAL, contacts: CONTACTD_CONTACTS,
             status: CONTACTD_STATUS, command: CONTACTD_COMMAND, ack: CONTACTD_ACK,
             events: CONTACTD_EVENTS}
  residual_decimation: 1   # publish every Nth tick's residuals (1..1000000)
  status_hz: 10            # 0.1..1000
  contacts_hz: 200         # contacts_t heartbeat (10..10000; docs/supervisor.md)

# Health: INIT -> RUNNING <-> DEGRADED (an F/T sensor stale), FAULT (joint data
# stale or non-finite; the observer resets when it returns).
health:
  recover_ms: 1          # joints fresh this long before leaving INIT/FAULT
  sensor_settle_ms: 100  # a stale sensor is valid again after this long (5/K at K = 50/s)
  init_grace_ms: 100     # INIT waits this long for every F/T sensor
  init_timeout_ms: 2000  # INIT -> FAULT without joint data
  # A 6-axis sensor's wrench that the 6-axis sensor above it does not see is a
  # reading of its own (a glitch, an offset), not a contact: the sensor is
  # invalid ("not seen by the sensor above it"; docs/safety.md). Default true.
  cross_check: true

# Command channel (tare, reset_observer, set_thresholds, set_payload, identify_payload,
# clear_payload), off by default: then
# the channel is not even subscribed. On, every command must be signed with the
# key in key_file (hex, readable by the service user only; docs/lcm.md).
commands:
  enabled: false
  # key_file: /etc/contactd/command.key
  max_skew_ms: 2000             # command utime within this of the daemon's clock (10..60000)
  rate_hz: 5                    # accepted commands per second (0.01..100) ...
  burst: 5                      # ... after a burst of this many (1..100)
  reset_min_interval_ms: 1000   # reset_observer at most this often (100..600000)
  force_on: [2, 60]             # set_thresholds bounds, N (never above 150)
  moment_on: [0.5, 20]          # N m (never above 50)
  tare_max_qd: 0.01             # rad/s (0..0.1)
  tare_ms: 100                  # 1..10000
  tare_max_joint_residual: 2.0  # N m (0..50)
  tare_max_change: [1.0, 0.1]   # N, N m: a reading that moves more during a tare aborts it
  payload_max_qd: 0.05          # rad/s: set_payload / clear_payload refused above (0..0.5)
  identify_ms: 200              # identify_payload's window at rest (tare_max_qd, tare_max_change; 1..10000)
