# Figs. 3 and 4: pose estimation with zero input (u = 0) from a fixed "random" true state
# (every tendon within +-20 mm) and the estimator's InitState (straight arm).
scenario:
  name: zero_input
  mode: zero
  duration: 15.0                 # [s]
  initial_state: [0.012, -0.015, 0.003, -0.008, 0.017, -0.009, 0.019, -0.004, -0.013]  # [m]
