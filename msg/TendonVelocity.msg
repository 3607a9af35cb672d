# Tendon-length rate command u = q_dot (Eq. 5), segment-major like TendonState.
Header header
float64[] velocities          # dl_ij/dt [m/s], 3 N entries
float64 gate                  # weight w of Eq. 15 applied to this command (0 or 1 in the paper)
