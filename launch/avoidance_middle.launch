<?xml version="1.0"?>
<!-- Fig. 6b: a sphere moves past the middle segment (Ataka et al., IROS 2016). Scenario: config/scenarios/obstacle_middle.yaml.
     roslaunch continuum_navigation avoidance_middle.launch [rviz:=true] [record:=path.bag] [sim_time:=true] [speed:=1.0] -->
<launch>
  <arg name="rviz" default="true"/>
  <arg name="record" default=""/>
  <arg name="sim_time" default="true"/>
  <arg name="speed" default="1.0"/>
  <arg name="duration" default=""/>
  <arg name="seed" default=""/>
  <arg name="eta" default=""/>
  <arg name="output" default="screen"/>
  <arg name="monitor" default="false"/>
  <arg name="summary_file" default=""/>
  <arg name="avoidance_config" default="$(find continuum_navigation)/config/avoidance.yaml"/>
  <arg name="machines" default=""/>
  <arg name="plant_machine" default=""/>
  <arg name="estimator_machine" default=""/>
  <arg name="controller_machine" default=""/>
  <arg name="rviz_machine" default=""/>
  <arg name="plant" default="true"/>
  <arg name="estimator" default="true"/>
  <arg name="controller" default="true"/>
  <arg name="node_prefix" default=""/>
  <arg name="estimator_input" default="command"/>
  <arg name="model" default="constant_curvature"/>
  <arg name="mount" default="config"/>
  <arg name="tendon_limits" default=""/>
  <arg name="common_mode" default=""/>
  <arg name="command_smoothing" default=""/>
  <arg name="body_speed_max" default=""/>
  <arg name="uncertainty_margin" default=""/>
  <arg name="process_noise" default=""/>
  <arg name="process_noise_modes" default=""/>
  <arg name="actuation_noise" default=""/>
  <arg name="sensor_offset_x" default=""/>
  <arg name="sensor_offset_y" default=""/>
  <arg name="sensor_offset_z" default=""/>
  <arg name="nodelet" default="false"/>
  <arg name="nodelet_shared_thread" default="true"/>
  <arg name="cosserat_config" default="$(find continuum_navigation)/config/cosserat.yaml"/>
  <arg name="workspace" default="false"/>
  <include file="$(find continuum_navigation)/launch/include/simulation.launch" pass_all_args="true">
    <arg name="scenario" value="obstacle_middle"/>
  </include>
</launch>
