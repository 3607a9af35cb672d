# Batch evaluation of the estimator (Sec. IV-A): Table I parameters, N = 3, true state
# and initial estimate uniform in +-20 mm per tendon, 10 s at 40 Hz.
#   rosrun continuum_navigation evaluate --config config/evaluation.yaml --scenario zero_input
# The other groups are in config/estimator.yaml, config/tracker.yaml and config/manipulator.yaml
# (control period and tendon limits; an estimate outside them counts as a physically impossible
# state): pass those files too, or rely on the same defaults.
scenario:
  duration: 10.0                # simulated time per trial [s]
  convergence_tolerance: 2.0e-3 # converged: max |x_hat - x| below this at the end [m]
  initial_state_range: 0.02     # true l_ij uniform in +-range [m]
  initial_estimate_range: 0.02  # InitState l_ij uniform in +-range [m]
  # circle scenario only (ignored by the others):
  circle_radius: 0.015          # [m]
  circle_period: 5.0            # [s]
  circle_settle_time: 1.0       # wait after full activation before the circle starts [s]
