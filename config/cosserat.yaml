# The Cosserat rod the plant simulator runs with model:=cosserat (docs/cosserat.md): every field of
# CosseratRodParameters with its default. Material: the nitinol backbone of Rao et al., Front.
# Robot. AI 2021; geometry, limits and rates come from manipulator.yaml.
cosserat:
  youngs_modulus: 54.0e+9      # E [Pa]
  poisson_ratio: 0.33          # for G [-]
  backbone_radius: 7.0e-4      # [m]
  backbone_density: 6450.0     # [kg/m^3]
  added_linear_mass: 0.0       # disks and tendons, smeared [kg/m]
  payload: 0.0                 # at the tip [kg]
  tendon_stiffness: 2.0e+4     # each tendon, actuator to end disk [N/m]
  gravity_x: 0.0               # base frame [m/s^2]: upright; mounted horizontally:
  gravity_y: 0.0               #   gravity_x: -9.81, gravity_z: 0.0
  gravity_z: -9.81
  sensor_offset_x: 0.0         # each segment's sensor in its end disk's frame [m]
  sensor_offset_y: 0.004
  sensor_offset_z: 0.0
  nodes_per_segment: 40
  tolerance: 1.0e-10           # fixed point [m]
  max_iterations: 200
