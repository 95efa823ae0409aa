<?xml version="1.0"?>
<!-- A two-finger mimic gripper, hand-written for docs/models.md (not a vendor's model): one
     actuated joint (finger_joint) and three joints that mimic it, as in the Robotiq 2F and
     OnRobot RG grippers.  The left tip keeps its finger parallel (multiplier -1); the right
     finger mirrors the left, its tip curls (multiplier 1, offset 0.05 rad).  Nothing else
     moves: locking the gripper would leave no joint, so it loads as one coupled coordinate. -->
<robot name="two_finger_gripper">
  <link name="palm">
    <inertial><origin xyz="0 0 0.03" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial>
  </link>
  <link name="left_knuckle">
    <inertial><origin xyz="0.01 0 0.025" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="2e-05" ixy="0" ixz="1e-06" iyy="2.2e-05" iyz="0" izz="5e-06"/></inertial>
  </link>
  <link name="left_tip">
    <inertial><origin xyz="0.005 0 0.02" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="8e-06" ixy="0" ixz="0" iyy="9e-06" iyz="0" izz="3e-06"/></inertial>
  </link>
  <link name="right_knuckle">
    <inertial><origin xyz="0.01 0 0.025" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="2e-05" ixy="0" ixz="1e-06" iyy="2.2e-05" iyz="0" izz="5e-06"/></inertial>
  </link>
  <link name="right_tip">
    <inertial><origin xyz="0.005 0 0.02" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="8e-06" ixy="0" ixz="0" iyy="9e-06" iyz="0" izz="3e-06"/></inertial>
  </link>
  <joint name="finger_joint" type="revolute">
    <parent link="palm"/><child link="left_knuckle"/>
    <origin xyz="0.03 0 0.06" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.8" effort="5" velocity="2"/>
  </joint>
  <joint name="left_tip_joint" type="revolute">
    <parent link="left_knuckle"/><child link="left_tip"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0" effort="5" velocity="2"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="right_knuckle_joint" type="revolute">
    <parent link="palm"/><child link="right_knuckle"/>
    <origin xyz="-0.03 0 0.06" rpy="0 0 3.141592653589793"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.8" effort="5" velocity="2"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="right_tip_joint" type="revolute">
    <parent link="right_knuckle"/><child link="right_tip"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/>
    <mimic joint="finger_joint" multiplier="1" offset="0.05"/>
  </joint>
</robot>
