<?xml version="1.0"?>
<!--
  The ros2_control description of the test bed with mock_components/GenericSystem, for
  people who have ros2_control: the four actuators theta_1..3 (revolute, rad) and delta
  (the prismatic carriage, m), position commands, position and velocity states. The initial
  values put the robot at t_I's first pose (0.39345 m, 0.66923 m, 0 rad) at delta = 0, where
  the mock driver starts too. For the real bed, replace the plugin by the bed's hardware
  component and keep the joint names in step with config/testbed.yaml (joint_names).

  Not runnable here; its tags, attributes, plugin and hardware parameters are checked
  against ros2_control's Jazzy sources in test/data/ros2_control_jazzy/
  (test/test_ros2_control_files.py).
-->
<robot name="rrr_testbed">
  <ros2_control name="rrr_testbed" type="system">
    <hardware>
      <plugin>mock_components/GenericSystem</plugin>
      <param name="calculate_dynamics">false</param>
    </hardware>
    <joint name="theta_1">
      <command_interface name="position">
        <param name="min">-6.283185307179586</param>
        <param name="max">6.283185307179586</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">2.73655999</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
    <joint name="theta_2">
      <command_interface name="position">
        <param name="min">-6.283185307179586</param>
        <param name="max">6.283185307179586</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.1532675</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
    <joint name="theta_3">
      <command_interface name="position">
        <param name="min">-6.283185307179586</param>
        <param name="max">6.283185307179586</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">1.74995501</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
    <joint name="delta">
      <command_interface name="position">
        <param name="min">-0.5</param>
        <param name="max">0.5</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
  </ros2_control>
</robot>
