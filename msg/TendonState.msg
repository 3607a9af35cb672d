# Tendon-length deviations of a tendon-driven continuum manipulator, true or estimated.
# Ordering is segment-major: [l_11 l_12 l_13 l_21 ... l_N3]; tendon j of segment i has
# length L + l_ij [m]. Tendon j sits at angle sigma_j = (j-1) * 2 pi / 3 about the segment's
# base z axis, at radius d from the backbone.
Header header
uint8 num_segments            # N, segments of the manipulator
uint8 active_segments         # n <= N, segments the estimator currently estimates (N for the true state)
float64[] deviations          # l_ij [m], 3 * active_segments entries
float64[] covariance          # P, row-major (3n x 3n) [m^2]; empty for the true state
float64[] tip_positions       # p(x, chi_i) for i = 1..n, stacked xyz in the world frame [m]
float64[] tip_covariance      # per active tip, row-major 3x3 position covariance [m^2]; empty for the true state
float64 estimation_error      # epsilon of Eq. 15: sum over active tips of |y_hat_i - y_i| [m]; 0 for the true state
float64[] sample_covariance   # per backbone sample of the active segments (the tf frames <prefix>/sample_XX from the base to the last active tip), row-major 3x3 position covariance propagated from P [m^2]; empty for the true state
