<?xml version="1.0"?>
<!-- The pipeline of a real arm, without the arm (docs/hardware.md): the simulator behind
     stand-in drivers that publish what real ones would, an NDI Aurora-like tracker (a tf frame
     per sensor, millimetres, a field generator frame rotated and offset from the base) and a
     ros_control-like velocity interface (motor velocities in, joint states out), and the
     package's bridges in front of them.
       phase:=calibrate  drive the arm through the calibration and write the registration
       phase:=run        estimation and avoidance of `scenario` through both bridges, with that
                         registration
     roslaunch continuum_navigation hardware_standin.launch phase:=calibrate
     roslaunch continuum_navigation hardware_standin.launch phase:=run [rviz:=true] [nodelet:=true] -->
<launch>
  <arg name="phase" default="run" doc="calibrate | run"/>
  <arg name="registration" default="$(env HOME)/.ros/continuum_navigation_standin_registration.yaml"
       doc="written by phase calibrate, read by phase run"/>
  <arg name="scenario" default="obstacle_middle" doc="phase run: scenario file in config/scenarios/"/>
  <arg name="world_from_tracker"
       default="{translation: [0.25, -0.3, 0.1], rotation: [0.3575, -0.715, 0.1788, 0.5736]}"
       doc="where the stand-in's field generator is (what the calibration must find)"/>
  <arg name="rviz" default="false"/>
  <arg name="speed" default="1.0" doc="pace in x real time; 0 = as fast as the pipeline answers"/>
  <arg name="duration" default="" doc="phase run: override scenario/duration [s]"/>
  <arg name="seed" default="" doc="override tracker/seed"/>
  <arg name="output" default="screen"/>
  <arg name="monitor" default="false" doc="phase run: scenario_monitor.py progress and summary"/>
  <arg name="summary_file" default="" doc="with monitor: the summary as JSON"/>
  <arg name="queue_size" default="10000"/>
  <arg name="config_dir" default="$(find continuum_navigation)/config"/>
  <arg name="nodelet" default="false"
       doc="phase run: pose_estimator and avoidance_controller as nodelets of one manager (docs/ros.md#nodelets)"/>
  <arg name="nodelet_shared_thread" default="true"
       doc="with nodelet:=true, the two nodelets on one thread of their own (false: the manager's worker threads)"/>
  <arg name="calibrate" value="$(eval phase == 'calibrate')"/>

  <param name="/use_sim_time" value="true"/>

  <!-- The "hardware": the simulated arm and its drivers. -->
  <node name="plant_simulator" pkg="continuum_navigation" type="plant_simulator" required="true"
        output="$(arg output)">
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/tracker.yaml"/>
    <rosparam unless="$(arg calibrate)" command="load"
              file="$(arg config_dir)/scenarios/$(arg scenario).yaml"/>
    <rosparam if="$(arg calibrate)">
      scenario: {name: calibration, mode: zero, duration: 0.0}
    </rosparam>
    <param if="$(eval duration != '')" name="scenario/duration" type="double" value="$(arg duration)"/>
    <param if="$(eval seed != '')" name="tracker/seed" value="$(arg seed)"/>
    <param name="publish_clock" value="true"/>
    <param name="speed" type="double" value="$(arg speed)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
    <param name="wait_for_subscribers" value="$(eval 1 if monitor else 0)"/>
    <remap from="tracker/tip_positions" to="simulated_tracker/tip_positions"/>
    <remap from="tendon_velocity" to="plant/tendon_velocity"/>
  </node>
  <node name="tracker_standin" pkg="continuum_navigation" type="tracker_standin.py"
        output="$(arg output)">
    <rosparam param="world_from_tracker" subst_value="true">$(arg world_from_tracker)</rosparam>
    <param name="output" value="tf"/>
    <param name="units" value="mm"/>
  </node>
  <node name="motor_standin" pkg="continuum_navigation" type="motor_standin.py"
        output="$(arg output)">
    <rosparam command="load" file="$(arg config_dir)/actuator_bridge.yaml"/>
  </node>

  <!-- The package, as on a real arm. -->
  <node name="tracker_bridge" pkg="continuum_navigation" type="tracker_bridge"
        output="$(arg output)">
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/tracker_bridge_aurora.yaml"/>
    <rosparam unless="$(arg calibrate)" command="load" file="$(arg registration)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>
  <node name="actuator_bridge" pkg="continuum_navigation" type="actuator_bridge"
        output="$(arg output)">
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/actuator_bridge.yaml"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>
  <node if="$(arg calibrate)" name="calibrate_registration" pkg="continuum_navigation"
        type="calibrate_registration" required="true" output="$(arg output)">
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/calibration.yaml"/>
    <param name="output" value="$(arg registration)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>
  <group unless="$(arg calibrate)">
    <node if="$(arg nodelet)" name="continuum_navigation_manager" pkg="nodelet" type="nodelet"
          args="manager" output="$(arg output)">
      <param name="shared_thread" value="$(arg nodelet_shared_thread)"/>
      <!-- The loaders' /use_sim_time (simulation.launch says why). -->
      <param name="loader_use_sim_time" value="false"/>
    </node>
    <node name="pose_estimator" pkg="$(eval 'nodelet' if nodelet else 'continuum_navigation')"
          type="$(eval 'nodelet' if nodelet else 'pose_estimator')"
          args="$(eval 'load continuum_navigation/PoseEstimator continuum_navigation_manager' if nodelet else '')"
          output="$(arg output)">
      <remap if="$(arg nodelet)" from="/use_sim_time"
             to="continuum_navigation_manager/loader_use_sim_time"/>
      <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
      <rosparam command="load" file="$(arg config_dir)/estimator.yaml"/>
      <param name="input" value="measured_state"/>
      <param name="queue_size" value="$(arg queue_size)"/>
    </node>
    <node name="avoidance_controller"
          pkg="$(eval 'nodelet' if nodelet else 'continuum_navigation')"
          type="$(eval 'nodelet' if nodelet else 'avoidance_controller')"
          args="$(eval 'load continuum_navigation/AvoidanceController continuum_navigation_manager' if nodelet else '')"
          output="$(arg output)">
      <remap if="$(arg nodelet)" from="/use_sim_time"
             to="continuum_navigation_manager/loader_use_sim_time"/>
      <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
      <rosparam command="load" file="$(arg config_dir)/avoidance.yaml"/>
      <param name="queue_size" value="$(arg queue_size)"/>
    </node>
    <node if="$(arg monitor)" name="scenario_monitor" pkg="continuum_navigation"
          type="scenario_monitor.py" output="screen">
      <param name="summary_file" value="$(arg summary_file)"/>
    </node>
    <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz"
          args="-d $(find continuum_navigation)/rviz/continuum_navigation.rviz"/>
  </group>
</launch>
