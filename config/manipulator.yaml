# Manipulator geometry and sampling, Table I of Ataka et al. (IROS 2016).
manipulator:
  num_segments: 3            # N [-]
  segment_length: 0.12       # L, nominal segment and tendon length [m]
  tendon_radius: 0.0134      # d, tendon distance from the backbone [m]
  samples_per_segment: 10    # backbone samples per segment (tf frames, markers, collision capsules)
  psps_per_segment: 5        # points subjected to potential per segment (Sec. IV)
