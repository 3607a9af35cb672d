# calibrate_registration (docs/hardware.md): the configurations the arm is driven through and
# how each is recorded. Without `configurations` the node uses the straight arm and three bends
# of the whole arm, towards each tendon, with every tendon deviating by at most `bend`.
bend: 0.005            # largest tendon deviation of the default bends [m]
# configurations:      # or your own: a list of 3 N tendon deviations [m] each, e.g. for N = 3
#   - [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
#   - [-0.005, 0.0025, 0.0025, -0.005, 0.0025, 0.0025, -0.005, 0.0025, 0.0025]
gain: 2.0              # proportional gain of the moves [1/s] (velocity capped by the arm's limit)
tolerance: 2.0e-4      # a configuration is reached when every tendon is this close [m]
settle_time: 0.5       # held still before recording [s]
frames: 40             # tracker frames averaged per configuration
move_timeout: 30.0     # a configuration not reached in this time fails the calibration [s]
min_spread: 0.005      # the tips must spread this much across their principal line [m]
parent_frame: world    # the arm's base frame, the nodes' world frame
