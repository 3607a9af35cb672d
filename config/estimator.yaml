# Multi-stage EKF pose estimator (Sec. III-A, Algorithm 1). Table I: Q, R, delta.
# Delta t is manipulator/dt (manipulator.yaml).
# Read by the estimator node (ROS parameters ~estimator/...) and by `evaluate --config`.
estimator:
  process_noise: 1.0e-10         # Q = process_noise I [m^2] (Table I)
  actuation_noise: 0.0           # relative error of the commanded motion [-]: Q += (a dt u)^2
  measurement_noise: 2.5e-5      # R = measurement_noise I [m^2] (Table I, (5 mm)^2)
  initial_covariance: 1.3333333333333333e-4  # P0 = initial_covariance I [m^2]: (20 mm)^2 / 3
  init_state: 0.0                # InitState(): every tendon of a new segment [m] (0 = straight)
  activation_threshold: 5.0e-3   # delta [m] (Table I)
  activation: normalised_innovation  # normalised_innovation (scale-free) | filtered_residual | single_sample (paper) | all_segments (standard EKF)
  activation_window: 20          # moving-average length / minimum readings per stage [samples]
  activation_tip_stddev: 1.0e-3  # filtered_residual: last active tip's position std must be below this [m]
  activation_confidence: 0.99    # normalised_innovation: confidence of the chi-square innovation test [-]
  activation_covariance_ratio: 0.25  # normalised_innovation: last tip's posterior covariance below this x R [-]
  outlier_gate_confidence: 0.9999  # drop a tip reading beyond the chi^2(3) quantile at this confidence (0 = no gate) [-]
  outlier_reacquire_readings: 8  # after this many dropped readings in a row, take the arm to have moved and use the next [samples]
  update_iterations: 5           # 1 = plain EKF (Eq. 8); > 1 = iterated EKF
  iteration_tolerance: 1.0e-4    # stop re-linearising once no tendon moved this much [m]
  state_bound_fraction: 0.9      # estimate kept in |l_ij| <= fraction * L
  process_noise_modes: 2         # 1 = one EKF with Q; M > 1 = interacting multiple model, mode j with Q ratio^j (docs/estimation.md)
  process_noise_mode_ratio: 0.01 # factor between consecutive process-noise modes [-]
  process_noise_mode_switch: 0.01  # probability per dt of leaving a mode [-]
  process_noise_mode_nominal_switch: 3.0e-4  # ... of leaving the nominal mode (Q itself); 0 = process_noise_mode_switch
  sensor_offset_x: 0.0           # each EM sensor in its segment's tip frame [m] (0: at the tip, Eq. 7)
  sensor_offset_y: 0.0
  sensor_offset_z: 0.0
