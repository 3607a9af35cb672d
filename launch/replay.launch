<?xml version="1.0"?>
<!-- Plays a recorded bag (record:= of any scenario launch file) with its simulated clock into rviz.
     roslaunch continuum_navigation replay.launch bag:=/path/run.bag [rate:=1.0] [loop:=false]
                                                   [rviz:=true] [rviz_config:=...]
     The player owns /clock (use_sim_time true); the bag's own /clock is left out (play_bag.py).
     The launch ends when the bag ends (unless loop:=true). -->
<launch>
  <arg name="bag" doc="path of the bag to play"/>
  <arg name="rate" default="1.0" doc="playback rate in x recorded speed"/>
  <arg name="loop" default="false" doc="play the bag again and again"/>
  <arg name="start" default="0.0" doc="start this many seconds into the bag [s]"/>
  <arg name="rviz" default="true" doc="start rviz with rviz_config"/>
  <arg name="rviz_config" default="$(find continuum_navigation)/rviz/continuum_navigation.rviz"/>

  <!-- ($(eval) must make up a whole attribute, hence the flag as its own arg.) -->
  <arg name="loop_flag" value="$(eval '--loop' if str(loop).lower() in ('true', '1') else '')"/>

  <param name="/use_sim_time" value="true"/>

  <node name="player" pkg="continuum_navigation" type="play_bag.py" required="true" output="screen"
        args="$(arg bag) --rate $(arg rate) --start $(arg start) --quiet
              $(arg loop_flag)"/>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(arg rviz_config)"/>
</launch>
