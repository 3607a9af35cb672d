<?xml version="1.0"?>
<!-- The actuator bridge: tendon_velocity as motor velocities for ros_control, joint_states as
     measured_state (docs/hardware.md).
     roslaunch continuum_navigation actuator_bridge.launch [config:=my_motors.yaml] -->
<launch>
  <arg name="config" default="$(find continuum_navigation)/config/actuator_bridge.yaml"
       doc="the bridge's YAML: output, tendons (joint, pulley radius, gear ratio, sign, limit)"/>
  <arg name="manipulator_config" default="$(find continuum_navigation)/config/manipulator.yaml"/>
  <arg name="queue_size" default="1" doc="queue depth of the bridge's streams"/>
  <arg name="output" default="screen" doc="node output: screen | log"/>
  <node name="actuator_bridge" pkg="continuum_navigation" type="actuator_bridge"
        respawn="true" respawn_delay="1" output="$(arg output)">
    <rosparam command="load" file="$(arg manipulator_config)"/>
    <rosparam command="load" file="$(arg config)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>
</launch>
