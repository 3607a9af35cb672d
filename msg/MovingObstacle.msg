# A moving obstacle at header.stamp of its ObstacleArray; it keeps moving at constant velocity.
# (Named MovingObstacle so that its C++ type does not clash with the core struct
# continuum_navigation::Obstacle of obstacle.hpp.)
# Dimensions by shape:
#   SPHERE:   [radius]
#   BOX:      [size_x, size_y, size_z]
#   CYLINDER: [radius, length]   (axis on local z, centred on its origin)
#   CAPSULE:  [radius, length]   (length of the cylindrical part, axis on local z)
# Accepted: every dimension in [1e-6, 1e3] m (a capsule's length from 0), the origin within
# 1e4 m of the frame's, speeds up to 1e3 m/s and 1e3 rad/s; an array with any other is refused.
uint8 SPHERE=0
uint8 BOX=1
uint8 CYLINDER=2
uint8 CAPSULE=3
string id
uint8 shape
float64[] dimensions           # [m]
geometry_msgs/Pose pose        # in the array's header.frame_id
geometry_msgs/Twist velocity   # [m/s], [rad/s]
