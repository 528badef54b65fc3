<?xml version="1.0"?>
<!-- Copyright 2026 swarm_clf developers. SPDX-License-Identifier: Apache-2.0

     Publish a recorded bag back onto the graph at its recorded timing.
       ros2 launch swarm_bringup replay.launch.xml bag:=bags/reference/clf_ca_n6_seed1 \
         topic_regex:='/robot_[0-9]+/pose' rate:=10.0
     As in swarm.launch.xml, each <param name= value=> comes after its node's file. -->
<launch>
  <arg name="bag" description="Bag to replay: a rosbag2 directory or an .mcap file"/>
  <arg name="rate" default="1.0" description="Replay speed factor: 2.0 replays twice as fast"/>
  <arg name="topic_regex" default=""
       description="Replay only the topics this regular expression matches; empty: all"/>
  <arg name="loop" default="false" description="Replay the bag again and again"/>

  <node pkg="swarm_recorder" exec="replay_node" name="replay_node" output="screen"
        on_exit="shutdown">
    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>
    <param name="bag" type="str" value="$(var bag)"/>
    <param name="rate" type="float" value="$(var rate)"/>
    <param name="topic_regex" type="str" value="$(var topic_regex)"/>
    <param name="loop" type="bool" value="$(var loop)"/>
  </node>
</launch>
