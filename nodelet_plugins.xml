<library path="lib/libcontinuum_navigation_nodelets">
  <class name="continuum_navigation/PlantSimulator"
         type="continuum_navigation::ros_glue::PlantSimulatorNodelet" base_class_type="nodelet::Nodelet">
    <description>plant_simulator as a nodelet: the simulated arm, EM tracker, obstacles and /clock.</description>
  </class>
  <class name="continuum_navigation/PoseEstimator"
         type="continuum_navigation::ros_glue::PoseEstimatorNodelet" base_class_type="nodelet::Nodelet">
    <description>pose_estimator as a nodelet: the multi-stage EKF (Algorithm 1) on the tracker frames.</description>
  </class>
  <class name="continuum_navigation/AvoidanceController"
         type="continuum_navigation::ros_glue::AvoidanceControllerNodelet" base_class_type="nodelet::Nodelet">
    <description>avoidance_controller as a nodelet: the PSP potential-field controller (Eqs. 12-15) on the estimate.</description>
  </class>
</library>
