# One frame of the EM tracker: the position of the sensor embedded at the tip of every segment
# (Eq. 7), expressed in header.frame_id (the manipulator base / world frame).
Header header
geometry_msgs/Point[] positions   # [m], one per segment, bottom segment first
bool[] valid                      # false where the sensor dropped out this frame (position then undefined)
