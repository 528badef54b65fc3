<?xml version="1.0"?>
<!-- Copyright 2026 swarm_clf developers. SPDX-License-Identifier: Apache-2.0

     The whole swarm graph: metrics_node (records the bag), controller_node and the
     plant (simulator_node, or plant:=<name> plant_package:=<package> for any installed
     plant), each with the one parameter file, then its robot profile's (profile:=gritsbot:
     config/gritsbot.yaml, whose '/**' section overrides swarm.yaml's), and the run's values.
       ros2 launch swarm_bringup swarm.launch.xml num_robots:=10 strategy:=sa seed:=3
     XML cannot look a plant's package up from its entry point, so both are arguments.
     A plant ignores the values it does not declare (arena_width with robotarium_plant).
     Every <param name= value=> comes after the <param from=> of its node: launch_ros
     passes them in that order, each name/value pair in a '/**' section of a file of its
     own, so it overrides the file (whose '/**' section is last, see swarm.yaml).
     test/test_launch_files.py checks every name, package, executable and default here. -->
<launch>
  <arg name="num_robots" default="6" description="Number of robots N"/>
  <arg name="strategy" default="clf_ca"
       description="Switching law: any strategy registered in swarm_core.strategies (README's strategy table); the controller refuses another, naming them"/>
  <arg name="timing_mode" default="lockstep"
       description="lockstep (as fast as the controller answers, with /clock) or realtime">
    <choice value="lockstep"/>
    <choice value="realtime"/>
  </arg>
  <arg name="transport" default="per_robot"
       description="per_robot topics, batched frames (large N), or both">
    <choice value="per_robot"/>
    <choice value="batched"/>
    <choice value="both"/>
  </arg>
  <arg name="profile" default="table1"
       description="Robot profile (swarm_core.profiles): config/&lt;profile&gt;.yaml of swarm_ros after swarm.yaml; table1 (the paper's) or gritsbot (the Robotarium's robot, V2's limits)">
    <choice value="table1"/>
    <choice value="gritsbot"/>
  </arg>
  <arg name="plant" default="simulator_node"
       description="The plant: an installed one (entry points swarm_clf.plants), e.g. simulator_node or robotarium_plant (then integrator:=euler in the parameter file)"/>
  <arg name="plant_package" default="swarm_kinematic_sim"
       description="The plant's package: swarm_kinematic_sim (simulator_node), swarm_robotarium (robotarium_plant)"/>
  <arg name="arena_width" default="3.2"
       description="Width of the initial-position rectangle [m]; grow it with N (a plant that declares it)"/>
  <arg name="arena_height" default="2.0"
       description="Height of the initial-position rectangle [m]; grow it with N (a plant that declares it)"/>
  <arg name="seed" default="1" description="Seed of the random initial poses"/>
  <arg name="duration" default="40.0"
       description="Simulated time [s], then the simulator and the recorder exit; 0 = forever"/>
  <arg name="pose_timeout" default="5.0"
       description="Wait for the rest of a pose set [s]: 5.0 in lockstep, 0.2 in realtime"/>
  <arg name="run_name" default=""
       description="Name of the bag folder; empty: run_&lt;date&gt;_&lt;time&gt;"/>
  <arg name="bag_dir" default="bags" description="Folder of the bags"/>
  <arg name="markers" default="false"
       description="true: also start markers_node, the swarm for RViz or Foxglove on /swarm/markers"/>
  <arg name="namespace" default="/"
       description="ROS namespace of the whole graph, e.g. /lab1: two graphs share a domain"/>

  <node pkg="swarm_recorder" exec="metrics_node" name="metrics_node"
        namespace="$(var namespace)" output="screen"
        on_exit="shutdown">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param from="$(find-pkg-share swarm_ros)/config/$(var profile).yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="transport" type="str" value="$(var transport)"/>
    <param name="pose_timeout" type="float" value="$(var pose_timeout)"/>
    <param name="run_name" type="str" value="$(var run_name)"/>
    <param name="bag_dir" type="str" value="$(var bag_dir)"/>
  </node>

  <node pkg="swarm_clf_controller" exec="controller_node" name="controller_node"
        namespace="$(var namespace)"
        output="screen">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param from="$(find-pkg-share swarm_ros)/config/$(var profile).yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="transport" type="str" value="$(var transport)"/>
    <param name="strategy" type="str" value="$(var strategy)"/>
    <param name="pose_timeout" type="float" value="$(var pose_timeout)"/>
  </node>

  <node pkg="swarm_clf_controller" exec="markers_node" name="markers_node"
        namespace="$(var namespace)" output="screen" if="$(var markers)">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param from="$(find-pkg-share swarm_ros)/config/$(var profile).yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="transport" type="str" value="$(var transport)"/>
    <param name="pose_timeout" type="float" value="$(var pose_timeout)"/>
  </node>

  <!-- The plant ends the launch when it exits: its run is over, or it failed to start
       (its error is the launch's last word). The recorder finishes its bag first. -->
  <node pkg="$(var plant_package)" exec="$(var plant)" name="$(var plant)"
        namespace="$(var namespace)" output="screen" on_exit="shutdown">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param from="$(find-pkg-share swarm_ros)/config/$(var profile).yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="transport" type="str" value="$(var transport)"/>
    <param name="seed" type="int" value="$(var seed)"/>
    <param name="timing_mode" type="str" value="$(var timing_mode)"/>
    <param name="duration" type="float" value="$(var duration)"/>
    <param name="arena_width" type="float" value="$(var arena_width)"/>
    <param name="arena_height" type="float" value="$(var arena_height)"/>
  </node>
</launch>
