# Multi-stage EKF (Algorithm 1, Eq. 8-11), Table I defaults.
estimator:
  process_noise: 1.0e-10               # Q = process_noise I [m^2] (Table I)
  measurement_noise: 2.5e-5            # R = measurement_noise I [m^2] (Table I, (5 mm)^2)
  initial_covariance: 1.3333333333e-4  # P0 diagonal of a newly active segment [m^2], (20 mm)^2/3
  init_state: 0.0                      # InitState(): tendon deviations of a new segment [m]
  activation_threshold: 0.005          # delta [m] (Table I)
  activation: filtered_residual        # filtered_residual | single_sample (paper) | all_segments (standard EKF)
  activation_window: 20                # filter length and minimum dwell per stage [samples]
  activation_tip_stddev: 0.001         # last active tip's position std must be below this [m]
  state_bound_fraction: 0.9            # |l_ij| estimate bound, fraction of L [-]
  dt: 0.025                            # Delta t of Eq. 6 [s] (Table I)
