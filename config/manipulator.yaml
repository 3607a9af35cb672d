# Manipulator geometry and sampling, Table I of Ataka et al. (IROS 2016).
manipulator:
  num_segments: 3            # N [-]
  segment_length: 0.12       # L, nominal segment and tendon length [m]
  tendon_radius: 0.0134      # d, tendon distance from the backbone [m]
  samples_per_segment: 10    # backbone samples per segment (tf frames, markers, collision capsules)
  psps_per_segment: 5        # points subjected to potential per segment (Sec. IV)
  # The arm's limits and control period: read by every part (plant, estimator, controller).
  # The plant, estimator and avoidance groups accept the same fields (e.g. plant/dt), which then
  # set them for all; two different values of one quantity are refused.
  dt: 0.025                  # control period Delta t [s] (Table I, 40 Hz)
  tendon_min: -0.03          # lower limit of every tendon deviation l_ij [m]
  tendon_max: 0.03           # upper limit of every tendon deviation l_ij [m]
  tendon_velocity_max: 0.05  # limit of every |dl_ij/dt| [m/s]
  body_radius: 0.015         # radius of the body capsules; rho is measured from their surface [m]
