# Actuator bridge (docs/hardware.md): nine tendons of a three-segment arm, each on a pulley of
# 6 mm radius behind a 26:1 gearhead, driven by a ros_control JointGroupVelocityController whose
# joints are listed in the same order. Loaded into the actuator_bridge node's namespace.
output: group              # group: one Float64MultiArray | per_joint: one Float64 per tendon
command_topic: joint_group_velocity_controller/command
command_timeout: 0.1       # no tendon_velocity for this long: zero velocities [s]
rate: 50.0                 # zero commands while holding and diagnostics [Hz]
joint_state_timeout: 0.1   # no complete joint_states for this long: WARN [s]
zero_at_start: false       # true: the motors' first positions are the straight arm
pulley_radius: 0.006       # r [m], for every tendon that does not set its own
gear_ratio: 26.0           # g, motor turns per pulley turn [-]
velocity_limit: 800.0      # |motor velocity| limit [rad/s]; a command beyond it is scaled as a whole
# Segment-major: segment 1 tendons 1-3, then segment 2, ... Each: joint (the motor's joint name in
# joint_states), and optionally topic (per_joint), pulley_radius, gear_ratio, sign (+1: the
# motor's positive direction lengthens the tendon), velocity_limit, zero_position (the motor
# position of the straight arm [rad]).
tendons:
  - {joint: tendon_1_1}
  - {joint: tendon_1_2}
  - {joint: tendon_1_3}
  - {joint: tendon_2_1}
  - {joint: tendon_2_2}
  - {joint: tendon_2_3}
  - {joint: tendon_3_1, sign: -1}
  - {joint: tendon_3_2, sign: -1}
  - {joint: tendon_3_3, sign: -1}
