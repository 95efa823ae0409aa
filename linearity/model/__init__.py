"""The model layer: URDF/xacro → :class:`~linearity.model.robot.Robot` (10 inertial parameters per
link), URDF checks, springs and actuators as data, physical validity and inertia repair, ROS
package paths (:mod:`linearity.model.packages`)."""
