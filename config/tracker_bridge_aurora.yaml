# Tracker bridge for an NDI Aurora with three 6-DOF sensors, one at the tip of each segment,
# whose ROS driver publishes a tf frame per sensor under the field generator's frame, in
# millimetres (docs/hardware.md). Loaded into the tracker_bridge node's namespace.
input: tf                    # tf | pose | transform | pose_array
units: mm                    # the driver's length unit: mm | m
tracker_frame: aurora        # the field generator's frame, the parent of the sensor frames
rate: 80.0                   # tf input: polls per second [Hz], about twice the driver's 40 Hz
sync_tolerance: 0.005        # readings this close in time form one frame [s]
max_delay: 0.05              # a frame with a sensor missing goes out this late at most [s]
reading_timeout: 0.1         # no frame for this long: WARN; ten times: ERROR [s]
time_jump_tolerance: 0.5     # a stamp this far back starts a new time line [s]
sensors:
  # source: the sensor's tf frame (input tf), topic (pose, transform) or index (pose_array).
  # segment: 1 = the bottom segment. offset: the segment's tip in the sensor's own frame, in
  # `units` (a sensor mounted 4 mm below the end disk along its axis: [0, 0, 4]).
  - {source: aurora_sensor_0, segment: 1, offset: [0.0, 0.0, 0.0]}
  - {source: aurora_sensor_1, segment: 2, offset: [0.0, 0.0, 0.0]}
  - {source: aurora_sensor_2, segment: 3, offset: [0.0, 0.0, 0.0]}
