<?xml version="1.0"?>
<!-- Registration of the tracker's frame to the arm's base (docs/hardware.md): drives the arm
     through config/calibration.yaml's configurations on tendon_velocity, reads
     tracker/tip_positions (the tracker bridge's, unregistered) and measured_state, and writes
     the bridge's registration file. Start it with the bridge and the arm running, and nothing
     else commanding the arm.
     roslaunch continuum_navigation calibrate_registration.launch [output:=path.yaml] -->
<launch>
  <arg name="output" default="$(env HOME)/.ros/continuum_navigation_registration.yaml"
       doc="the registration file written (load it with tracker_bridge.launch registration:=)"/>
  <arg name="config" default="$(find continuum_navigation)/config/calibration.yaml"/>
  <arg name="manipulator_config" default="$(find continuum_navigation)/config/manipulator.yaml"/>
  <arg name="measured_state" default="measured_state"
       doc="TendonState topic with the arm's measured tendon deviations (the simulator: true_state)"/>
  <arg name="queue_size" default="1"/>
  <node name="calibrate_registration" pkg="continuum_navigation" type="calibrate_registration"
        required="true" output="screen">
    <rosparam command="load" file="$(arg manipulator_config)"/>
    <rosparam command="load" file="$(arg config)"/>
    <param name="output" value="$(arg output)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
    <remap from="measured_state" to="$(arg measured_state)"/>
  </node>
</launch>
