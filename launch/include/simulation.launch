<?xml version="1.0"?>
<!--
  The three-node pipeline of one scenario (docs/ros.md), shared by every launch file in launch/:
    plant_simulator -> tracker/tip_positions -> pose_estimator -> estimated_state
      -> avoidance_controller -> tendon_velocity -> plant_simulator (and pose_estimator)
  Every node loads the same config/*.yaml files as the ROS-free evaluator; the scenario file goes
  to plant_simulator only (the controller follows the target it streams on target_state).
-->
<launch>
  <arg name="scenario" doc="scenario file name in config/scenarios/, without .yaml"/>
  <arg name="lockstep_timeout" default="1.0"
       doc="lock step (sim_time): how long the plant waits for a step's command, and the estimator for the command of a frame's interval, before each goes on [s wall]; the same for both, so that the estimator never predicts with an older command than the plant applied"/>
  <arg name="process_noise" default=""
       doc="override estimator/process_noise Q [m^2] (e.g. 1.0e-8 for a plant that is not the model: model:=cosserat)"/>
  <arg name="process_noise_modes" default=""
       doc="override estimator/process_noise_modes: 1 = one EKF with Q, 2 or more = an interacting multiple model over Q (Q, Q / 100, ...) that lets the tracker data decide how much of Q the arm shows"/>
  <arg name="actuation_noise" default=""
       doc="override estimator/actuation_noise a [-]: each prediction adds (a dt u_j)^2 to Q's diagonal, a relative error of the commanded motion (0: Q alone); empty: estimator.yaml's"/>
  <arg name="sensor_offset_x" default=""
       doc="override estimator/sensor_offset_x [m]: where each EM sensor sits in its segment's tip frame (position-only sensors beside the backbone, e.g. model:=cosserat's 4 mm: sensor_offset_y:=0.004)"/>
  <arg name="sensor_offset_y" default="" doc="override estimator/sensor_offset_y [m]"/>
  <arg name="sensor_offset_z" default="" doc="override estimator/sensor_offset_z [m] (along the backbone)"/>
  <arg name="activation" default=""
       doc="override estimator/activation: normalised_innovation | filtered_residual | single_sample | all_segments"/>
  <arg name="rviz" default="true" doc="start rviz with rviz_config"/>
  <arg name="rviz_config" default="$(find continuum_navigation)/rviz/continuum_navigation.rviz"/>
  <arg name="record" default="" doc="if set, record all topics to this bag path"/>
  <arg name="sim_time" default="true"
       doc="plant_simulator owns /clock and runs in lock step (deterministic, any speed)"/>
  <arg name="speed" default="1.0" doc="sim_time pace in x real time; 0 = as fast as possible"/>
  <arg name="duration" default="" doc="override scenario/duration [s]; 0 = run until stopped"/>
  <arg name="seed" default="" doc="override tracker/seed"/>
  <arg name="controller_mode" default="avoidance"
       doc="avoidance_controller ~mode: avoidance (toward the target) | zero (u = 0)"/>
  <arg name="eta" default="" doc="override avoidance/eta of the controller (0 = no avoidance, for comparison)"/>
  <arg name="output" default="screen" doc="node output: screen | log"/>
  <arg name="monitor" default="false" doc="print live progress and a summary (scenario_monitor.py)"/>
  <arg name="summary_file" default="" doc="with monitor: write the summary as JSON here"/>
  <arg name="wait_for_subscribers" default="$(eval (1 if monitor else 0) + (1 if record else 0))"
       doc="sim_time: start only when this many nodes listen to true_state (monitor, recorder, tests)"/>
  <arg name="queue_size" default="$(eval 10000 if sim_time else 1)"
       doc="queue depth of every data stream: 1 = the newest message wins; lock step keeps 250 s of 40 Hz so that a slower observer (rosbag, monitor) loses nothing"/>
  <arg name="config_dir" default="$(find continuum_navigation)/config"/>
  <arg name="avoidance_config" default="$(arg config_dir)/avoidance.yaml"
       doc="avoidance parameters of the controller (the body radius and limits every node reads are in manipulator.yaml)"/>
  <!-- Spreading the nodes over machines: machines:= a launch file with <machine> tags,
       *_machine:= the machine name of each node (empty = this machine). -->
  <arg name="machines" default="" doc="launch file with machine definitions"/>
  <arg name="plant_machine" default=""/>
  <arg name="estimator_machine" default=""/>
  <arg name="controller_machine" default=""/>
  <arg name="rviz_machine" default=""/>
  <!-- Starting the nodes by hand on each machine instead: run this launch file once per machine
       (same master) with only that machine's nodes enabled. -->
  <arg name="plant" default="true" doc="start plant_simulator here"/>
  <arg name="estimator" default="true" doc="start pose_estimator here"/>
  <arg name="controller" default="true" doc="start avoidance_controller here"/>
  <arg name="nodelet" default="false"
       doc="run plant_simulator, pose_estimator and avoidance_controller as nodelets in one manager process (messages passed as shared pointers, docs/ros.md#nodelets)"/>
  <arg name="nodelet_manager" default="continuum_navigation_manager" doc="with nodelet:=true, the manager's name"/>
  <arg name="nodelet_threads" default="2" doc="with nodelet:=true, the manager's worker threads"/>
  <arg name="nodelet_shared_thread" default="true"
       doc="with nodelet:=true, run the three nodelets on one thread of their own, one step after the other without a thread switch (false: on the manager's worker threads; docs/ros.md#nodelets)"/>
  <arg name="node_prefix" default=""
       doc="launch-prefix of the three nodes, e.g. 'chrt -f 50' for real-time priority (root or CAP_SYS_NICE)"/>
  <arg name="workspace" default="false"
       doc="the static workspace of workspace_config (a mounting plate at z = 0): avoided by the controller, counted in the plant's clearance"/>
  <arg name="workspace_config" default="$(arg config_dir)/workspace.yaml"/>
  <arg name="model" default="constant_curvature"
       doc="the plant's true body: constant_curvature (the estimator's own model) | cosserat (the Cosserat rod of cosserat_config under gravity, docs/cosserat.md)"/>
  <arg name="cosserat_config" default="$(arg config_dir)/cosserat.yaml"/>
  <arg name="mount" default="config"
       doc="with model:=cosserat, the direction of gravity in the base frame: config (cosserat_config's gravity_*) | upright (-z) | horizontal (-x) | hanging (+z); its magnitude is cosserat_config's"/>
  <arg name="tendon_limits" default=""
       doc="avoidance_controller's avoidance/tendon_limits: estimate | actuators (the actuators' deviations; here the plant's measured_state, its true deviations, stands in for the motors' encoders); empty: avoidance_config's"/>
  <arg name="common_mode" default=""
       doc="avoidance_controller's avoidance/common_mode: free | held (the common part of each segment's tendon motion only holds the actuators' pretension, for a backbone that cannot extend; reads measured_state like tendon_limits:=actuators); empty: avoidance_config's"/>
  <arg name="body_speed_max" default=""
       doc="avoidance_controller's avoidance/body_speed_max [m/s]: an escape's command (every command with avoidance_config's body_speed_scope: all) scaled down so that no point of the estimated body moves faster (0: off); empty: avoidance_config's"/>
  <arg name="command_smoothing" default=""
       doc="avoidance_controller's avoidance/command_smoothing mu [-]: mu^2 |u - u_prev|^2 in the qp against full-speed reversals of the command (0: off); empty: avoidance_config's"/>
  <arg name="uncertainty_margin" default=""
       doc="avoidance_controller's avoidance/uncertainty_margin k [-]: rho of Eq. 13 lowered by k standard deviations of the PSP's estimated position along the push (0: off); empty: avoidance_config's"/>
  <arg name="estimator_input" default="command"
       doc="pose_estimator ~input: command (tendon_velocity) | measured_state (measured tendon deviations; here the plant's measured_state, its true deviations, stands in for the motors' encoders)"/>

  <param name="/use_sim_time" value="$(arg sim_time)"/>
  <include if="$(eval machines != '')" file="$(arg machines)"/>

  <!-- nodelet:=true: the three nodes are nodelets of one manager (same names, parameters and
       topics); the manager takes node_prefix, and the plant's machine.
       Each `nodelet load` process only holds its nodelet's bond (steady timers): it reads
       its /use_sim_time from the manager's loader_use_sim_time (false), so that it does not
       take the plant's /clock at every lock step (docs/ros.md#nodelets). -->
  <node if="$(arg nodelet)" name="$(arg nodelet_manager)" pkg="nodelet" type="nodelet"
        args="manager" required="true" output="$(arg output)" machine="$(arg plant_machine)"
        launch-prefix="$(arg node_prefix)">
    <param name="num_worker_threads" value="$(arg nodelet_threads)"/>
    <param name="shared_thread" value="$(arg nodelet_shared_thread)"/>
    <param name="loader_use_sim_time" value="false"/>
  </node>

  <node if="$(arg plant)" name="plant_simulator"
        pkg="$(eval 'nodelet' if nodelet else 'continuum_navigation')"
        type="$(eval 'nodelet' if nodelet else 'plant_simulator')"
        args="$(eval 'load continuum_navigation/PlantSimulator ' + nodelet_manager if nodelet else '')"
        required="true" output="$(arg output)" machine="$(arg plant_machine)"
        launch-prefix="$(eval '' if nodelet else node_prefix)">
    <remap if="$(arg nodelet)" from="/use_sim_time"
           to="$(arg nodelet_manager)/loader_use_sim_time"/>
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/tracker.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/scenarios/$(arg scenario).yaml"/>
    <param if="$(eval duration != '')" name="scenario/duration" type="double"
           value="$(arg duration)"/>
    <param if="$(eval seed != '')" name="tracker/seed" value="$(arg seed)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
    <param name="lockstep_timeout" type="double" value="$(arg lockstep_timeout)"/>
    <param name="plant/model" value="$(arg model)"/>
    <rosparam if="$(eval model == 'cosserat')" command="load" file="$(arg cosserat_config)"/>
    <param if="$(eval model == 'cosserat' and mount != 'config')" name="cosserat/mount"
           value="$(arg mount)"/>
    <param name="publish_clock" value="$(arg sim_time)"/>
    <param name="speed" type="double" value="$(arg speed)"/>
    <param name="recording" value="$(eval record != '')"/>
    <param name="wait_for_subscribers" value="$(arg wait_for_subscribers)"/>
    <!-- The simulated encoders; in lock step the estimator and the controller that read them
         are connected before the first step (a tendon_limits from avoidance_config alone is not
         counted: the controller then holds until its first actuator state). -->
    <param name="publish_measured_state" value="true"/>
    <param name="wait_for_encoder_subscribers"
           value="$(eval (1 if estimator and estimator_input == 'measured_state' else 0) + (1 if controller and (tendon_limits == 'actuators' or common_mode == 'held') else 0))"/>
    <rosparam if="$(arg workspace)" command="load" file="$(arg workspace_config)"/>
    <!-- rosbag record -a subscribes topic by topic as it finds them: once it listens to
         true_state, give it a moment for the rest. -->
    <param if="$(eval record != '')" name="startup_delay" value="1.5"/>
  </node>

  <!-- The plant simulator is required: it ends the run. The estimator and the controller are
       restarted when they die; meanwhile the controller's watchdog holds the arm (u = 0), and
       after a restart it holds until the estimate covers every segment again. -->
  <node if="$(arg estimator)" name="pose_estimator"
        pkg="$(eval 'nodelet' if nodelet else 'continuum_navigation')"
        type="$(eval 'nodelet' if nodelet else 'pose_estimator')"
        args="$(eval 'load continuum_navigation/PoseEstimator ' + nodelet_manager if nodelet else '')"
        respawn="true" respawn_delay="1" output="$(arg output)"
        machine="$(eval plant_machine if nodelet else estimator_machine)"
        launch-prefix="$(eval '' if nodelet else node_prefix)">
    <remap if="$(arg nodelet)" from="/use_sim_time"
           to="$(arg nodelet_manager)/loader_use_sim_time"/>
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg config_dir)/estimator.yaml"/>
    <param if="$(eval activation != '')" name="estimator/activation" value="$(arg activation)"/>
    <param if="$(eval process_noise != '')" name="estimator/process_noise" type="double"
           value="$(arg process_noise)"/>
    <param if="$(eval process_noise_modes != '')" name="estimator/process_noise_modes"
           type="int" value="$(arg process_noise_modes)"/>
    <param if="$(eval actuation_noise != '')" name="estimator/actuation_noise" type="double"
           value="$(arg actuation_noise)"/>
    <param if="$(eval sensor_offset_x != '')" name="estimator/sensor_offset_x" type="double"
           value="$(arg sensor_offset_x)"/>
    <param if="$(eval sensor_offset_y != '')" name="estimator/sensor_offset_y" type="double"
           value="$(arg sensor_offset_y)"/>
    <param if="$(eval sensor_offset_z != '')" name="estimator/sensor_offset_z" type="double"
           value="$(arg sensor_offset_z)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
    <param name="input" value="$(arg estimator_input)"/>
    <param if="$(arg sim_time)" name="command_wait" type="double" value="$(arg lockstep_timeout)"/>
  </node>

  <node if="$(arg controller)" name="avoidance_controller"
        pkg="$(eval 'nodelet' if nodelet else 'continuum_navigation')"
        type="$(eval 'nodelet' if nodelet else 'avoidance_controller')"
        args="$(eval 'load continuum_navigation/AvoidanceController ' + nodelet_manager if nodelet else '')"
        respawn="true" respawn_delay="1" output="$(arg output)"
        machine="$(eval plant_machine if nodelet else controller_machine)"
        launch-prefix="$(eval '' if nodelet else node_prefix)">
    <remap if="$(arg nodelet)" from="/use_sim_time"
           to="$(arg nodelet_manager)/loader_use_sim_time"/>
    <rosparam command="load" file="$(arg config_dir)/manipulator.yaml"/>
    <rosparam command="load" file="$(arg avoidance_config)"/>
    <!-- No scenario here: the target streams from plant_simulator on target_state. -->
    <param name="mode" value="$(arg controller_mode)"/>
    <rosparam if="$(arg workspace)" command="load" file="$(arg workspace_config)"/>
    <param if="$(eval eta != '')" name="avoidance/eta" type="double" value="$(arg eta)"/>
    <param if="$(eval tendon_limits != '')" name="avoidance/tendon_limits"
           value="$(arg tendon_limits)"/>
    <param if="$(eval common_mode != '')" name="avoidance/common_mode"
           value="$(arg common_mode)"/>
    <param if="$(eval command_smoothing != '')" name="avoidance/command_smoothing" type="double"
           value="$(arg command_smoothing)"/>
    <param if="$(eval body_speed_max != '')" name="avoidance/body_speed_max" type="double"
           value="$(arg body_speed_max)"/>
    <param if="$(eval uncertainty_margin != '')" name="avoidance/uncertainty_margin"
           type="double" value="$(arg uncertainty_margin)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(arg rviz_config)"
        machine="$(arg rviz_machine)"/>

  <node if="$(arg monitor)" name="scenario_monitor" pkg="continuum_navigation"
        type="scenario_monitor.py" output="screen">
    <param name="summary_file" value="$(arg summary_file)"/>
  </node>

  <node if="$(eval record != '')" name="recorder" pkg="rosbag" type="record"
        args="--all --tcpnodelay --output-name=$(arg record)"/>
</launch>
