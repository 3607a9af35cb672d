# Simulated 3-DOF EM tracker, one sensor at every segment tip (Sec. IV).
tracker:
  noise_stddev: 0.005        # sigma per axis [m] (Sec. IV: 5e-3)
  dropout_probability: 0.0   # chance that one sensor gives no reading in a frame [-]
  seed: 0                    # random generator seed
