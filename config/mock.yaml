# Parameters of the node suite with the mock driver (ROS 2 params-file format). Used by
# rrr_bringup, launch/mock.launch.py and `ros2 run rrr_redundancy <node> --ros-args
# --params-file`. Every node also starts without it (same defaults). SI units: m, rad, s.
trajectory_planner:
  ros__parameters:
    trajectories_file: ''          # '' = the installed config/trajectories.yaml
    trajectory: t_I
    phi: 0.0                       # rad
    duration: 1.5                  # s, reconfigurations excluded
    rate_hz: 500.0                 # setpoint rate; must divide the 10 ms quantum
    vertex_handshake: true         # wait at each vertex until the manager grants it
    hold_ramp_time: 0.2            # s, hold/resume ramp of the motion clock
    path_dt: 0.01                  # s, sampling of /planned_path
    manager_timeout: 0.5           # s, hold when the manager's heartbeat stops
redundancy_manager:
  ros__parameters:
    strategy: discrete
    v_max: 3.0                     # m/s, delta
    a_max: 15.0                    # m/s^2, delta
    det_hard: 0.005                # plans keep |det A| >= this
    det_min: 0.01                  # discrete_on_demand thresholds
    gamma_max: 0.00075
    settle_tolerance: 0.0001       # m
    settle_velocity_tolerance: 0.005
    settle_count: 3
    settle_timeout: 5.0            # s, then fault
    state_timeout: 0.5             # s, fault (and hold) when /joint_states is silent in a run
    clock_timeout: 0.5             # s, fault when the planner clock is silent in a run
kinematics:
  ros__parameters:
    det_hard: 0.002                # refuse setpoints with |det A| below this
    theta_min: [-6.283185307179586, -6.283185307179586, -6.283185307179586]
    theta_max: [6.283185307179586, 6.283185307179586, 6.283185307179586]
    v_max: [20.0, 20.0, 20.0, 3.0] # rad/s x3, m/s
    step_slack: 0.005              # s
    max_step_dt: 0.1               # s, cap of the stamp difference in the step check
    max_stamp_age: 0.5             # s, refuse older (or future) pose setpoints
    state_timeout: 1.0             # s, hold when /joint_states is silent
    delta_timeout: 1.2             # s, hold when /delta_setpoint is silent
    delta_wait: 0.05               # s, a pose waits this long for its moving delta
mock_driver:
  ros__parameters:
    rate_hz: 250.0                 # simulation and /joint_states rate
    start_at_first_command: true     # the robot stands where the first command puts it
    initial_pose: [0.6, 0.34641016151377546, 0.0]   # used when start_at_first_command is false
    initial_delta: 0.0
    v_max: [20.0, 20.0, 20.0, 3.0]
    a_max_delta: 15.0
    lower: [-6.283185307179586, -6.283185307179586, -6.283185307179586, -0.5]
    upper: [6.283185307179586, 6.283185307179586, 6.283185307179586, 0.5]
    resolution: [0.0004363323129985824, 0.0004363323129985824, 0.0004363323129985824, 4.0e-05]
    step_slack: 0.005
    markers_rate_hz: 20.0
    fault_drop_commands: false
    fault_command_delay: 0.0
    fault_stuck_joint: ''
