# Fig. 5: the tip follows a circle while the multi-stage EKF estimates the pose. plant_simulator
# streams p_d(tau) and its velocity on target_state; the controller follows it on the estimated
# state, w (p_dot_d + c (p_d - p_hat)) as the tip task of Eq. 14, gated by Eq. 15.
scenario:
  name: circle
  mode: circle
  duration: 30.0                 # [s]
  initial_state: [0.004, -0.006, 0.002, -0.005, 0.008, -0.003, 0.006, -0.002, -0.004]  # [m]
  circle:
    centre: [0.0, 0.0, 0.33]     # [m]
    radius: 0.04                 # [m]
    period: 10.0                 # [s] per turn
