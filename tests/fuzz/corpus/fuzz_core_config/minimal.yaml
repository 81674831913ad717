model:
  urdf: rig.urdf
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  locked: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}
