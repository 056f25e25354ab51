<library path="joint_state_broadcaster">
  <class name="joint_state_broadcaster/JointStateBroadcaster" type="joint_state_broadcaster::JointStateBroadcaster" base_class_type="controller_interface::ControllerInterface">
  <description>
    The joint state broadcaster publishes the current states from ros2_control system.
  </description>
  </class>
</library>
