# Fig. 6b: a sphere of 1 cm radius moves at constant speed past the middle segment while the tip
# holds a static target; the controller sees only the estimated pose. On its straight path the
# sphere would hit the middle segment of the arm resting at the target (it passes about 1.2 cm from the
# backbone; body radius 1.5 cm + sphere radius 1 cm), so only avoidance keeps it clear.
scenario:
  name: obstacle_middle
  mode: avoidance
  duration: 30.0                  # [s]
  initial_state: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # straight arm [m]
  target: [0.06, 0.03, 0.31]      # p_d [m]
  obstacles:
    - id: sphere
      shape: sphere
      dimensions: [0.01]            # radius [m]
      position: [0.15, 0.002, 0.18] # at start_time [m]
      velocity: [-0.01, 0.0, 0.0]   # [m/s]
      start_time: 0.0               # [s]
