# Simulated manipulator (Eq. 6) of Ataka et al., IROS 2016.
plant:
  dt: 0.025          # sampling time Delta t [s] (Table I), 40 Hz
  tendon_min: -0.03  # lower limit of every tendon deviation l_ij [m]
  tendon_max: 0.03   # upper limit of every tendon deviation l_ij [m]
