<?xml version="1.0"?>
<!-- A two-link arm written as a ROS-style xacro description (an example for the loader:
     arguments, properties, a macro from an included file found with $(find …), and a
     package:// mesh).  linearity info models/xacro/two_link_description/urdf/two_link.urdf.xacro -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="two_link">
  <xacro:arg name="tip_mass" default="1.0"/>
  <xacro:property name="length" value="0.5"/>
  <xacro:include filename="$(find two_link_description)/urdf/macros.xacro"/>

  <link name="base"/>
  <xacro:arm_link name="link1" mass="2.0" length="${length}"/>
  <xacro:arm_link name="link2" mass="$(arg tip_mass)" length="${length}"/>
  <xacro:hinge name="joint1" parent="base" child="link1" z="0.0"/>
  <xacro:hinge name="joint2" parent="link1" child="link2" z="${length}"/>
</robot>
