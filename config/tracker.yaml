# The simulated EM tracker (Sec. IV): read by plant_simulator (~tracker/...) and by
# `evaluate --config`. Each evaluator trial seeds its own tracker; the node takes tracker/seed.
tracker:
  noise_stddev: 5.0e-3      # sigma per axis [m] (Sec. IV)
  dropout_probability: 0.0  # chance that a sensor gives no reading in a frame [-]
  outlier_probability: 0.0  # chance that a sensor's reading is an outlier, still flagged valid [-]
  outlier_magnitude: 0.075  # displacement of an outlier, random direction [m]
