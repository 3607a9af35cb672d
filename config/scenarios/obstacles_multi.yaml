# Several obstacles of different shapes (not a figure of the paper; the evaluator's
# obstacles_multi randomises three spheres): a sphere past the bottom segment (the path of Fig. 6a),
# then a box past the middle segment, then a vertical capsule past the top segment, one after the
# other, while the tip holds the target of Fig. 6. Each path would hit the arm resting at the
# target (eta:=0 shows it), so only avoidance keeps them clear.
scenario:
  name: obstacles_multi
  mode: avoidance
  duration: 45.0                  # [s]
  initial_state: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # straight arm [m]
  target: [0.06, 0.03, 0.31]      # p_d [m]
  obstacles:
    - id: sphere
      shape: sphere
      dimensions: [0.01]                # radius [m]
      position: [0.15, 0.020, 0.06]     # at start_time [m]
      velocity: [-0.01, 0.0, 0.0]       # [m/s]
      start_time: 0.0                   # [s]
    - id: box
      shape: box
      dimensions: [0.02, 0.02, 0.02]    # edge lengths [m]
      position: [0.0, -0.02, 0.17]      # at start_time: 7 cm before the resting arm [m]
      velocity: [0.012, 0.0, 0.0]       # [m/s]
      start_time: 20.0                  # [s]
    - id: capsule
      shape: capsule
      dimensions: [0.008, 0.03]         # radius, length of the cylinder (axis vertical) [m]
      position: [0.07, 0.0, 0.27]       # at start_time: beside the resting arm's top segment [m]
      velocity: [0.0, -0.01, 0.0]       # [m/s]
      start_time: 34.0                  # [s]
