model:
  urdf: rig.urdf
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_finger_joint1, panda_finger_joint2]
  locked: {panda_joint7: pi/4}
  sensors:
    - {name: ui, joint: ui_ft_joint, kind: torque1, axis: [0, 1, 1], reports: sensor_on_tool}
observer: {mode: baseline, gain_joints: 30, gains: {ui: 20, panda_joint3: 10}}
