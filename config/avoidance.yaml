# Whole-body obstacle avoidance (Sec. III-B of Ataka et al., IROS 2016). Table I: c, eta, rho0, omega.
# The body radius, tendon limits and control period are in manipulator.yaml.
avoidance:
  c: 2.0                      # attractor stiffness of Eq. 12 [1/s]
  eta: 2.0e-7                 # repulsion constant of Eq. 13 [m^4/s] (0 disables avoidance)
  rho0: 0.07                  # range of influence of Eq. 13 [m]
  omega: 0.06                 # gate threshold Omega of Eq. 15 on epsilon [m]
  min_distance: 0.001         # floor of rho in Eq. 13, used on overlap (strongest push out) [m]
  damping: 0.02               # lambda of the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1 [-]
  centering_gain: 1.0         # null-space pull of the tendons toward mid-range [1/s] (not in the paper; 0 = Eq. 14 only)
  combination: qp             # paper_sum = Eq. 14 of the paper (sum of damped pseudo-inverses); priority = repulsions stacked as the primary task, attraction and centering in its null space; qp = bounded QPs per step, repulsions as inequalities, tendon limits as bounds
  tendon_limits: estimate     # whose tendon deviations the length limits, centering and unwinding act on: estimate (the paper) | actuators (the motors' encoders, topic measured_state; for an arm that is not the constant-curvature model, docs/cosserat.md)
  approach_gain: 0.0          # velocity feed-forward k max(0, v_O . n) n added to Eq. 13 [-] (not in the paper; 0 = off)
  unwind_delay: 1.0           # tendon limits blocking the tip this long, no obstacle within rho0: unwind toward mid-range [s] (not in the paper; 0 = never)
  prediction_horizon: 0.5     # rho measured to the volume each obstacle sweeps over the next T seconds [s] (not in the paper; 0 = the obstacle as it is now)
  repulsion_weight: 1000000.0 # weight of a repulsion inequality against the tip task, combination qp only [-]
  lateral_escape: 0.5         # fraction of the push along an approaching obstacle's velocity removed: give way sideways, not ahead of it [-] (not in the paper; 0 = d rho / d p)
  escape_horizon: 2.0         # pinned by the tendon limits within rho0/2 of an obstacle: try one tendon at full speed, keep the move whose pose held for up to T seconds stays clearest [s] (not in the paper; 0 = off)
  uncertainty_margin: 0.0     # rho of Eq. 13 lowered by this many standard deviations of the PSP's estimated position along the push [-] (not in the paper; 0 = off)
  model_error_margin: 0.0     # rho of Eq. 13 lowered by this much more, for model error the covariance does not hold (a real arm is not constant curvature) [m] (not in the paper; 0 = off)
  command_smoothing: 0.0      # mu of mu^2 |u - u_prev|^2 in the qp: a full-speed reversal of the command costs what it costs a motor [-] (not in the paper; 0 = off)
  body_speed_max: 0.0         # largest speed of any PSP of the estimated body the command may give: the command is scaled down as a whole [m/s] (not in the paper; 0 = off)
  body_speed_scope: escape    # which commands body_speed_max limits: escape (the escape's moves, which whip the body; the combination's pushes keep their speed) | all
  common_mode: free           # the common part of a segment's three tendon motions (lengthens a constant-curvature segment): free (the paper) | held (for a backbone that cannot extend: tasks without it, each segment's mean deviation held at pretension, from the actuators' state; docs/avoidance.md)
  pretension: -0.002          # mean tendon deviation per segment that common_mode held keeps [m] (below 0: pulled taut)
  pretension_gain: 2.0        # rate at which common_mode held brings it there [1/s]
