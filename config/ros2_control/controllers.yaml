# ros2_control bring-up of the test bed: controller_manager, joint_state_broadcaster and the
# joint_trajectory_controller that hardware_interface forwards to (config/testbed.yaml).
#
# Not runnable here (ros2_control is not installable from pip). Every key, its type and its
# simple validation rules are checked against the Jazzy parameter definitions of
# ros2_control and ros2_controllers, copied in test/data/ros2_control_jazzy/
# (test/test_ros2_control_files.py). SI units: rad, m, s.
#
#   ros2 run controller_manager ros2_control_node --ros-args \
#     --params-file config/ros2_control/controllers.yaml \
#     -p robot_description:="$(cat config/ros2_control/rrr_testbed.ros2_control.xml)"
/**/controller_manager:
  ros__parameters:
    update_rate: 1000              # Hz: the JTC samples the suite's 1 ms grid at every update
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

/**/joint_state_broadcaster:
  ros__parameters:
    # publishes /joint_states with these joints (the suite's joint_names read them)
    joints: [theta_1, theta_2, theta_3, delta]
    interfaces: [position, velocity]
    use_urdf_to_filter: false      # the description holds the ros2_control tag only

/**/joint_trajectory_controller:
  ros__parameters:
    joints: [theta_1, theta_2, theta_3, delta]
    command_interfaces: [position]
    state_interfaces: [position, velocity]
    interpolation_method: splines
    # the suite streams chunks that replace each other: bridge from the last command, not
    # from the measured state, and accept chunks that end in motion (docs/nodes.md)
    interpolate_from_desired_state: true
    allow_nonzero_velocity_at_trajectory_end: true
    allow_partial_joints_goal: false
    # off: the suite ends every trajectory at rest (kinematics' starvation stop), and its
    # approach moves start where the controller holds, the last point sent; on a timeout
    # the JTC would hold the measured position instead (set_hold_position, Jazzy source)
    cmd_timeout: 0.0
    constraints:
      stopped_velocity_tolerance: 0.01
      goal_time: 0.0
      theta_1: {trajectory: 0.0, goal: 0.001}
      theta_2: {trajectory: 0.0, goal: 0.001}
      theta_3: {trajectory: 0.0, goal: 0.001}
      delta: {trajectory: 0.0, goal: 0.0001}
