# Parameters of the node suite with the mock driver (ROS 2 params-file format). Used by
# rrr_bringup, launch/mock.launch.py and `ros2 run rrr_redundancy <node> --ros-args
# --params-file`. Every node also starts without it (same defaults). SI units: m, rad, s.
/**/trajectory_planner:
  ros__parameters:
    trajectories_file: ''          # '' = the installed config/trajectories.yaml
    trajectory: t_I
    phi: 0.0                       # rad
    duration: 1.5                  # s, reconfigurations excluded
    sample_period: 0.001           # s, between the samples of /ee_trajectory
    lead_time: 0.045               # s, a command changes the motion this long after it
    preview_horizon: 0.6           # s, how far ahead the motion is committed and published
    publish_rate_hz: 5.0           # /ee_trajectory without commands (and after every one)
    monitor_rate_hz: 100.0         # /ee_pose_setpoint
    vertex_handshake: true         # wait at each vertex until the manager grants it
    hold_ramp_time: 0.2            # s, hold/resume ramp of the motion clock
    path_dt: 0.01                  # s, sampling of /planned_path
    manager_timeout: 0.5           # s, hold when the manager's heartbeat stops
/**/redundancy_manager:
  ros__parameters:
    strategy: discrete
    v_max: 3.0                     # m/s, delta
    a_max: 15.0                    # m/s^2, delta (what the plans use)
    det_hard: 0.005                # plans keep |det A| >= this
    det_min: 0.01                  # discrete_on_demand thresholds
    gamma_max: 0.00075
    settle_tolerance: 0.0001       # m
    settle_velocity_tolerance: 0.005
    settle_count: 3
    settle_timeout: 5.0            # s, then fault
    state_timeout: 0.5             # s, fault (and hold) when /joint_states is silent in a run
    planner_timeout: 0.5           # s, fault when /ee_trajectory is silent in a run
    kinematics_timeout: 0.25       # s, fault when kinematics sent nothing of what was forwarded
    lead_time: 0.045               # s, a change of delta's schedule starts this long after now
/**/kinematics:
  ros__parameters:
    det_hard: 0.002                # refuse trajectories with |det A| below this
    theta_min: [-6.283185307179586, -6.283185307179586, -6.283185307179586]
    theta_max: [6.283185307179586, 6.283185307179586, 6.283185307179586]
    v_max: [20.0, 20.0, 20.0, 3.0] # rad/s x3, m/s
    a_max: [2000.0, 2000.0, 2000.0, 20.0]   # rad/s^2 x3, m/s^2
    min_lead_time: 0.025           # s, each trajectory sent starts this long after now
    lead_time: 0.03                # s, a smooth stop replaces the future from this long ahead
    stop_ramp_time: 0.1            # s
    starvation_margin: 0.08        # s, stop when the trajectory ends this soon in motion
    state_timeout: 1.0             # s, stop and refuse when /joint_states is silent
    monitor_rate_hz: 100.0         # /actuator_setpoints
/**/mock_driver:
  ros__parameters:
    controller: joint_trajectory_controller   # takes /<controller>/joint_trajectory
    update_rate_hz: 1000.0         # the simulated controller_manager
    joint_states_rate_hz: 100.0    # the broadcaster; the updates run in batches of a period
    initial_pose: [0.39345, 0.66923, 0.0]   # where t_I (the default trajectory) starts
    initial_delta: 0.0
    v_max: [20.0, 20.0, 20.0, 3.0]
    a_max_delta: 20.0              # m/s^2, the hardware's (the plans use 15)
    lower: [-6.283185307179586, -6.283185307179586, -6.283185307179586, -0.5]
    upper: [6.283185307179586, 6.283185307179586, 6.283185307179586, 0.5]
    resolution: [0.0004363323129985824, 0.0004363323129985824, 0.0004363323129985824, 4.0e-05]
    markers_rate_hz: 10.0
    fault_drop_commands: false
    fault_command_delay: 0.0
    fault_stuck_joint: ''
