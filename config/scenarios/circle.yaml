# Fig. 5: the tip follows a circle while the multi-stage EKF estimates the pose. The command is
# u = J^+ (p_dot_d + c (p_d - p_hat)) on the estimated state, gated by Eq. 15.
scenario:
  name: circle
  mode: circle
  duration: 30.0                 # [s]
  initial_state: [0.004, -0.006, 0.002, -0.005, 0.008, -0.003, 0.006, -0.002, -0.004]  # [m]
  circle:
    centre: [0.0, 0.0, 0.33]     # [m]; dragged with the interactive marker in rviz
    radius: 0.04                 # [m]
    period: 10.0                 # [s] per turn
