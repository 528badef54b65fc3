<?xml version="1.0"?>
<!-- Copyright 2026 swarm_clf developers. SPDX-License-Identifier: Apache-2.0

     The swarm without the simulator, for real robots: controller_node sends each robot
     its bit on /<robot_prefix>_<i>/mode from the poses on /<robot_prefix>_<i>/pose (one
     localisation source that stamps a step's poses together), metrics_node records, and
     cmd_vel_adapter turns each bit into the robot's velocity command.
       ros2 launch swarm_bringup live.launch.xml num_robots:=8 run_name:=lab_1
     As in swarm.launch.xml, each <param name= value=> comes after its node's file. -->
<launch>
  <arg name="num_robots" default="6" description="Number of robots N"/>
  <arg name="robot_prefix" default="robot"
       description="Topics /&lt;prefix&gt;_&lt;i&gt;/pose and /&lt;prefix&gt;_&lt;i&gt;/mode"/>
  <arg name="strategy" default="clf_ca"
       description="Switching law: any strategy registered in swarm_core.strategies (README's strategy table); the controller refuses another, naming them"/>
  <arg name="pose_timeout" default="0.2"
       description="Wait for the rest of a pose set [s]; then missing robots get mode 0"/>
  <arg name="record" default="true" description="Record the run to a bag"/>
  <arg name="run_name" default=""
       description="Name of the bag folder; empty: run_&lt;date&gt;_&lt;time&gt;"/>
  <arg name="bag_dir" default="bags" description="Folder of the bags"/>
  <arg name="namespace" default="/"
       description="ROS namespace of the whole graph, e.g. /lab1: two graphs share a domain"/>
  <arg name="cmd_vel_topic" default="cmd_vel"
       description="Each robot's command topic under its name, e.g. diff_drive_controller/cmd_vel"/>

  <node pkg="swarm_recorder" exec="metrics_node" name="metrics_node"
        namespace="$(var namespace)" output="screen">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="robot_prefix" type="str" value="$(var robot_prefix)"/>
    <param name="pose_timeout" type="float" value="$(var pose_timeout)"/>
    <param name="record" type="bool" value="$(var record)"/>
    <param name="run_name" type="str" value="$(var run_name)"/>
    <param name="bag_dir" type="str" value="$(var bag_dir)"/>
  </node>

  <node pkg="swarm_clf_controller" exec="controller_node" name="controller_node"
        namespace="$(var namespace)"
        output="screen">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="robot_prefix" type="str" value="$(var robot_prefix)"/>
    <param name="strategy" type="str" value="$(var strategy)"/>
    <param name="pose_timeout" type="float" value="$(var pose_timeout)"/>
  </node>

  <node pkg="swarm_robots" exec="cmd_vel_adapter" name="cmd_vel_adapter"
        namespace="$(var namespace)" output="screen">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param name="num_robots" type="int" value="$(var num_robots)"/>
    <param name="robot_prefix" type="str" value="$(var robot_prefix)"/>
    <param name="cmd_vel_topic" type="str" value="$(var cmd_vel_topic)"/>
  </node>
</launch>
