<?xml version="1.0"?>
<!-- Makes this folder the ROS package "lift_drake" for Drake's package map:
     package://lift_drake/scissor_lift.sdf (see lift_drake.paths). -->
<package format="2">
  <name>lift_drake</name>
  <version>0.1.0</version>
  <description>The scissor lift of lift_drake as SDFormat.</description>
  <maintainer email="lift_drake@invalid">lift_drake</maintainer>
  <license>MIT</license>
</package>
