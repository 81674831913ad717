name: grasp
description: >
  Pick and place of a 2 kg part: the robot waits at the pick pose,
  takes the part at 1.0 s (the simulator fixes it to the TCP: from then on it
  loads every joint and sensor), lifts it and carries it to the place pose,
  where someone pushes the side of the hand for 0.4 s while the part is held;
  it lets go at 4.6 s and goes back. A supervisor sets the payload at the
  grasp and clears it at the release (tests/scenarios/commands/grasp.yaml
  for the replay); without that the part is a 20 N contact on the tool for as
  long as it is held. A scenario's commands, when it has any, are
  tests/scenarios/commands/<name>.yaml (tests/paper/accuracy.py replays with them).
seed: 1501
duration: 6.5
rig: ../../config/rig.yaml
controller: {kp: [600, 600, 600, 600, 250, 150, 50], kd: [50, 50, 50, 50, 20, 15, 8], feedforward: inverse_dynamics}
perturb: {mass: 0.005, com: 0.001, inertia: 0.01, viscous: 0.01}
joints: {counts_per_rev: 1048576, vel_resolution: 0.0001, tau_noise: 0.02}
ft:
  all: {force_noise: 0.083, moment_noise: 0.0033}
trajectory:
  - {t: 0.0, q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.8]}     # pick pose, the tool pointing down
  - {t: 1.3, q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.8]}     # grasp at 1.0, the gripper closed by 1.3
  - {t: 2.8, q: [0.9, 0.1, 0.2, -1.7, 0.3, 1.8, 1.6]}      # lift and carry
  - {t: 4.8, q: [0.9, 0.1, 0.2, -1.7, 0.3, 1.8, 1.6]}      # place pose; push 3.0-3.4; release at 4.6
  - {t: 6.1, q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.8]}     # back
grasps:
  # The part as config/rig.yaml's preset part_2kg describes it.
  - name: part
    link: panda_hand_tcp
    mass: 2.0
    com: [0, 0, 0.025]
    inertia: [0.002417, 0, 0, 0.003017, 0, 0.002733]
    attach: 1.0
    release: 4.6
forces:
  - name: push_hand
    link: panda_hand
    point: [0.05, 0.02, 0.03]      # side of the hand cylinder (radius 0.05, axis along y)
    force: [-15.0, 4.0, 0.0]
    frame: link
    profile: {type: step, t0: 3.0, t1: 3.4}
