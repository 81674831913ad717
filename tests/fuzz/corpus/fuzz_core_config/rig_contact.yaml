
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
  # Observer gains K, 1/s (residual bandwidth K/(2*pi) Hz). The update is the
  # trapezoidal (Tustin) rule, stable for every K > 0; K*dt << 1 keeps the
  # discrete filter close to the continuous one (50/s * 125 us = 0.006).
  gain_joints: 50
  gain_sensors: 50
  # Optional per-coordinate overrides: a joint name with a number, or a sensor
  # name with one number (all its coordinates) or a list of 6 (ft6) / 1 (torque1).
  gains:
    ee_ft: [60, 60, 60, 60, 60, 60]


contact:
  defaults: {force_on: 8, force_off: 5, moment_on: 2, moment_off: 1.2, on_ticks: 8, off_ticks: 80, min_force: 3, moment_tol: 0.5}
  segments:
    base_ft: {force_on: 20, force_off: 12}
  joints: {default: 2.0, panda_joint7: 1.0}
  graze_chord: 0.002
  ccd_tolerance: 1.0e-5
  engine: auto
