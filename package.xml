<?xml version="1.0"?>
<package format="3">
  <name>continuum_navigation</name>
  <version>0.1.0</version>
  <description>
    Real-time whole-body pose estimation (multi-stage EKF from segment-tip EM trackers) and
    potential-field obstacle avoidance for tendon-driven multi-segment continuum manipulators,
    after Ataka et al., IROS 2016.
  </description>
  <maintainer email="maintainers@continuum-navigation.org">continuum_navigation maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>eigen</depend>
  <depend>libfcl-dev</depend>
  <depend>roscpp</depend>
  <depend>rosgraph_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>interactive_markers</depend>
  <depend>yaml-cpp</depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>
</package>
