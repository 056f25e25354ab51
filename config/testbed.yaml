# Parameters of the node suite on the test bed (ROS 2 params-file format), used by
# launch/testbed.launch.py: hardware_interface forwards to a ros2_control
# joint_trajectory_controller (or samples for a forward_command_controller); the measured
# state comes from joint_state_broadcaster on /joint_states. SI units: m, rad, s.
/**:
  ros__parameters:
    # the bed's names of theta_1, theta_2, theta_3 and delta, in this order, as
    # joint_state_broadcaster publishes them: the manager and kinematics read /joint_states
    # by them, in any order, and ignore every other joint (hardware_interface: joints below)
    joint_names: [theta_1, theta_2, theta_3, delta]
/**/trajectory_planner:
  ros__parameters:
    trajectory: t_I
    phi: 0.0
    duration: 1.5
    lead_time: 0.045
    preview_horizon: 0.6
    publish_rate_hz: 5.0
    vertex_handshake: true
    hold_ramp_time: 0.2
    manager_timeout: 0.5           # s, hold when the manager's heartbeat stops
/**/redundancy_manager:
  ros__parameters:
    strategy: discrete
    v_max: 3.0
    a_max: 15.0
    settle_tolerance: 0.0001
    settle_velocity_tolerance: 0.005
    settle_count: 5
    settle_timeout: 5.0
    state_timeout: 0.5             # s, fault (and hold) when /joint_states is silent in a run
    planner_timeout: 0.5
    kinematics_timeout: 0.25
/**/kinematics:
  ros__parameters:
    det_hard: 0.002
    v_max: [20.0, 20.0, 20.0, 3.0]
    a_max: [2000.0, 2000.0, 2000.0, 20.0]
    min_lead_time: 0.025
    state_timeout: 1.0             # the backstop; the hardware interface trips at 0.1 s
    # the feedback's plausibility: |measured - commanded| per joint (rad x3, m), and a
    # reading unchanged this long while its command moves this far is a frozen encoder.
    # Tune from the bed's tracking: /diagnostics kinematics tracking_worst_ratio
    tracking_tolerance: [0.05, 0.05, 0.05, 0.005]
    frozen_time: 0.25
    frozen_motion: [0.01, 0.01, 0.01, 0.001]
    clock_tolerance: 0.1           # s, ROS time must run with the steady clock: else a fault
/**/hardware_interface:
  ros__parameters:
    controller_type: joint_trajectory_controller   # or forward_command_controller
    controller: joint_trajectory_controller
    # hardware joint names in the controller's order, and the /actuator_trajectory name of each
    joints: [theta_1, theta_2, theta_3, delta]
    trajectory_names: [theta_1, theta_2, theta_3, delta]
    lower: [-6.283185307179586, -6.283185307179586, -6.283185307179586, -0.5]
    upper: [6.283185307179586, 6.283185307179586, 6.283185307179586, 0.5]
    v_max: [20.0, 20.0, 20.0, 3.0]
    max_start_error: [0.02, 0.02, 0.02, 0.002]
    state_timeout: 0.1
    max_command_age: 0.05          # s, a trajectory whose first point is older is refused
    starvation_margin: 0.02
    clock_tolerance: 0.1           # s, a jump or standstill of ROS time: stop, deactivate
    rate_hz: 1000.0                # forward_command_controller only
