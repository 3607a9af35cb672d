# A moving obstacle at header.stamp of its ObstacleArray; it keeps moving at constant velocity.
# (Named MovingObstacle so that its C++ type does not clash with the core struct
# continuum_navigation::Obstacle of obstacle.hpp.)
# Dimensions by shape:
#   SPHERE:   [radius]
#   BOX:      [size_x, size_y, size_z]
#   CYLINDER: [radius, length]   (axis on local z, centred on its origin)
#   CAPSULE:  [radius, length]   (length of the cylindrical part, axis on local z)
uint8 SPHERE=0
uint8 BOX=1
uint8 CYLINDER=2
uint8 CAPSULE=3
string id
uint8 shape
float64[] dimensions           # [m]
geometry_msgs/Pose pose        # in the array's header.frame_id
geometry_msgs/Twist velocity   # [m/s], [rad/s]
