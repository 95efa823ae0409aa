<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- a slender link along z: point-mass-like rod of the given mass and length, a box mesh -->
  <xacro:macro name="arm_link" params="name mass length">
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 ${length / 2}" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * length * length / 12}" ixy="0" ixz="0"
                 iyy="${mass * length * length / 12}" iyz="0" izz="${mass * 0.0004}"/>
      </inertial>
      <visual>
        <origin xyz="0 0 ${length / 2}" rpy="0 0 0"/>
        <geometry><mesh filename="package://two_link_description/meshes/link.stl" scale="1 1 ${length / 0.5}"/></geometry>
      </visual>
      <collision>
        <origin xyz="0 0 ${length / 2}" rpy="0 0 0"/>
        <geometry><box size="0.04 0.04 ${length * 0.8}"/></geometry>
      </collision>
    </link>
  </xacro:macro>
  <xacro:macro name="hinge" params="name parent child z">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/><child link="${child}"/>
      <origin xyz="0 0 ${z}" rpy="0 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-2.0" upper="2.0" effort="20" velocity="2"/>
    </joint>
  </xacro:macro>
</robot>
