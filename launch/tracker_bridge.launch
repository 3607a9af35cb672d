<?xml version="1.0"?>
<!-- The tracker bridge: tracker/tip_positions from a tracker driver (docs/hardware.md).
     roslaunch continuum_navigation tracker_bridge.launch [config:=my_tracker.yaml]
               [registration:=~/.ros/continuum_navigation_registration.yaml] -->
<launch>
  <arg name="config" default="$(find continuum_navigation)/config/tracker_bridge_aurora.yaml"
       doc="the bridge's YAML: input, units, tracker_frame, sensors"/>
  <arg name="registration" default=""
       doc="calibrate_registration's output: published on /tf_static (empty: none, the tracker frame is registered elsewhere)"/>
  <arg name="manipulator_config" default="$(find continuum_navigation)/config/manipulator.yaml"/>
  <arg name="queue_size" default="1" doc="queue depth of the bridge's streams"/>
  <arg name="output" default="screen" doc="node output: screen | log"/>
  <node name="tracker_bridge" pkg="continuum_navigation" type="tracker_bridge"
        respawn="true" respawn_delay="1" output="$(arg output)">
    <rosparam command="load" file="$(arg manipulator_config)"/>
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval registration != '')" command="load" file="$(arg registration)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>
</launch>
