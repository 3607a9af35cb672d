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
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>tf2</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>interactive_markers</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>yaml-cpp</depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>


  <!-- Tests: rostest and gtest for the suites; xvfb, imagemagick and xdotool for the rviz tests
       (which also use xwd and xwininfo of Debian's x11-apps and x11-utils, no rosdep keys: the
       rviz tests fail naming the missing tool); iproute2, openssh-server/-client and
       python3-paramiko for the two-machine test (which also needs root or sudo). -->
  <test_depend>rostest</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>imagemagick</test_depend>
  <test_depend>xdotool</test_depend>
  <test_depend>python3-pil</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>iproute2</test_depend>
  <test_depend>openssh-server</test_depend>
  <test_depend>openssh-client</test_depend>
  <test_depend>python3-paramiko</test_depend>
  <!-- Benchmarks (bench/, optional: built when found). -->
  <build_depend>benchmark</build_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
