# The arm's static surroundings (docs/avoidance.md#the-static-workspace): obstacles that do not
# move, in the world (base) frame, avoided by the controller like the moving ones and counted by
# the simulator and the evaluator. Load it into avoidance_controller and plant_simulator
# (launch argument workspace:=true), or pass it to `evaluate --workspace`.
# Each obstacle: id, shape (sphere | box | cylinder | capsule), dimensions [m] (sphere: radius;
# box: x, y, z sizes; cylinder, capsule: radius, length along their z axis), position [m],
# orientation (roll, pitch, yaw [rad], optional), touches_base (true for what holds the
# base: the body capsules that always touch it, within one body radius of the base, are not
# checked against it) and range_of_influence (its own rho0 of Eq. 13 [m], optional; 0 or absent:
# avoidance/rho0).
workspace:
  obstacles:
    # The mounting plate: its top face is the base plane z = 0. The upright arm's body is 9 mm
    # above it, so with avoidance/rho0 (70 mm) it would push on every pose; it is felt within
    # 15 mm (docs/avoidance.md#the-static-workspace).
    - {id: plate, shape: box, dimensions: [0.6, 0.6, 0.02], position: [0.0, 0.0, -0.01],
       touches_base: true, range_of_influence: 0.015}
