name: decoupling
description: >
  The paper's decoupling experiment (Fig. 4): a 10 Nm sinusoidal torque
  disturbance on joint 5 while the arm follows a joint trajectory from the
  minimum-condition-number configuration of the tool-centre-point Jacobian
  (cond 7.47, geometric Jacobian in m and rad, found by search) across a
  singularity of the full 6-D Cartesian space (q5 through 0 with q6 near
  pi, at t = 3.6 s: the smallest singular value falls to 2e-6, cond 1e6, in
  make paper's 0.5 ms samples). Exact model, no noise: the observer's
  errors against ground truth are the method's own. The joint torque is
  internal to the arm, so the true external wrench behind every F/T sensor
  is zero throughout; only tau_ext[4] is non-zero.
seed: 4
duration: 4.5
rig: ../../config/rig.yaml
controller: {kp: [600, 600, 600, 600, 250, 150, 50], kd: [50, 50, 50, 50, 20, 15, 8], feedforward: inverse_dynamics, feedback: 'true'}
trajectory:
  - {t: 0.0, q: [0.0, -1.52868, -1.06804, -2.48391, -0.277176, 0.222244, 0.0]}
  - {t: 3.0, q: [0.0, -0.0992, 2.2348, -0.4670, -0.5, 3.1325, 2.0508]}
  - {t: 4.2, q: [0.0, -0.0992, 2.2348, -0.4670, 0.5, 3.1325, 2.0508]}
torques:
  - {joint: panda_joint5, amplitude: 10.0, profile: {type: sine, t0: 0.0, freq_hz: 1.0}}
