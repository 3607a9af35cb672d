# A desired tip position p_d and its velocity at header.stamp, in header.frame_id (empty: the
# controller's world frame). The target moves on at that velocity until the next message; a static
# target has velocity 0. The plant simulator streams the scenario's target (static or the Fig. 5
# circle) on `target_state`; the controller follows it with the velocity as a feed-forward.
std_msgs/Header header
geometry_msgs/Point position    # p_d [m]
geometry_msgs/Vector3 velocity  # dp_d/dt [m/s]
