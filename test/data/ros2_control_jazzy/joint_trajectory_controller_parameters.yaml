joint_trajectory_controller:
  joints: {
    type: string_array,
    default_value: [],
    description: "Joint names of the system",
    read_only: true,
    validation: {
      unique<>: null,
      size_gt<>: [0],
    }
  }
  command_joints: {
    type: string_array,
    default_value: [],
    description: "Joint names to control. If left empty, ``joints`` will be used. This parameters can be used if:
      \n\n
        * JTC is used in a controller chain where command and state interfaces don't have same names.

        * If the number of command joints is smaller than the degrees-of-freedom. For example to track the state and error of passive joints. ``command_joints`` must then be a subset of ``joints``.",
    read_only: true,
    validation: {
      unique<>: null,
    }
  }
  command_interfaces: {
    type: string_array,
    default_value: [],
    description: "Command interfaces provided by the hardware interface for all joints",
    read_only: true,
    validation: {
      unique<>: null,
      size_gt<>: [0],
      subset_of<>: [["position", "velocity", "acceleration", "effort",]],
      "joint_trajectory_controller::command_interface_type_combinations": null,
    }
  }
  state_interfaces: {
    type: string_array,
    default_value: [],
    description: "State interfaces provided by the hardware for all joints.",
    read_only: true,
    validation: {
      unique<>: null,
      size_gt<>: [0],
      subset_of<>: [["position", "velocity", "acceleration",]],
      "joint_trajectory_controller::state_interface_type_combinations": null,
    }
  }
  speed_scaling: {

    initial_scaling_factor: {
      type: double,
      default_value: 1.0,
      read_only: true,
      description: "The initial value of the scaling factor if no exchange with hardware takes place.",
      validation: {
        gt_eq<>: 0.0,
      }
    },

    state_interface: {
      type: string,
      default_value: "",
      read_only: true,
      description: "Fully qualified name of the speed scaling state interface name"
    },

    command_interface: {
      type: string,
      default_value: "",
      read_only: true,
      description: "Command interface name used for setting the speed scaling factor on the hardware."
    }
  }
  allow_partial_joints_goal: {
    type: bool,
    default_value: false,
    description: "Allow joint goals defining trajectory for only some joints.",
  }
  open_loop_control: {
    type: bool,
    default_value: false,
    description: "deprecated: use ``interpolate_from_desired_state`` and set feedback gains to zero instead",
    read_only: true,
  }
  interpolate_from_desired_state: {
    type: bool,
    default_value: false,
    description: "Interpolate from the current desired state when receiving a new trajectory.
      \n\n
      The controller ignores the states provided by hardware interface but using last commands as states for starting the trajectory interpolation.
      \n\n
      This is useful if hardware states are not following commands, i.e., an offset between those (typical for hydraulic manipulators).
      Furthermore, it is necessary if you have a reference trajectory that you send over multiple messages (e.g. for MPC-style trajectory planning).
      \n\n
      If this flag is set, the controller tries to read the values from the command interfaces on activation.
      If they have real numeric values, those will be used instead of state interfaces.
      Therefore it is important set command interfaces to NaN (i.e., ``std::numeric_limits<double>::quiet_NaN()``) or state values when the hardware is started.\n",
    read_only: true,
  }
  allow_integration_in_goal_trajectories: {
    type: bool,
    default_value: false,
    description: "Allow integration in goal trajectories to accept goals without position or velocity specified",
  }
  set_last_command_interface_value_as_state_on_activation: {
    type: bool,
    default_value: true,
    description: "When set to true, the last command interface value is used as both the current state and the last commanded state upon activation. If an interface (e.g. velocity) is available only as state and not command, the state is used. Use this to prevent sagging/jumps on activation when using soft or compliant hardware. When set to false, the current state is used for both.",
  }
  action_monitor_rate: {
    type: double,
    default_value: 20.0,
    description: "Rate to monitor status changes when the controller is executing action (``control_msgs::action::FollowJointTrajectory``)",
    read_only: true,
    validation: {
      gt_eq: [0.1]
    }
  }
  interpolation_method: {
    type: string,
    default_value: "splines",
    description: "The type of interpolation to use, if any",
    read_only: true,
    validation: {
      one_of<>: [["splines", "none"]],
    }
  }
  allow_nonzero_velocity_at_trajectory_end: {
    type: bool,
    default_value: false,
    description: "If false, the last velocity point has to be zero or the goal will be rejected",
  }
  cmd_timeout: {
    type: double,
    default_value: 0.0, # seconds
    description: "Timeout after which the input command is considered stale.
     Timeout is counted from the end of the trajectory (the last point).
     ``cmd_timeout`` must be greater than ``constraints.goal_time``, otherwise ignored.
     If zero, timeout is deactivated",
  }
  gains:
    __map_joints:
      p: {
        type: double,
        default_value: 0.0,
        description: "Proportional gain :math:`k_p` for PID"
      }
      i: {
        type: double,
        default_value: 0.0,
        description: "Integral gain :math:`k_i` for PID"
      }
      d: {
        type: double,
        default_value: 0.0,
        description: "Derivative gain :math:`k_d` for PID"
      }
      i_clamp: {
        type: double,
        default_value: .inf,
        description: "[Deprecated, use i_clamp_max/i_clamp_min] Integral clamp. Symmetrical in both positive and negative direction."
      }
      i_clamp_max: {
        type: double,
        default_value: .inf,
        description: "Upper integral clamp."
      }
      i_clamp_min: {
        type: double,
        default_value: -.inf,
        description: "Lower integral clamp."
      }
      ff_velocity_scale: {
        type: double,
        default_value: 0.0,
        description: "Feed-forward scaling :math:`k_{ff}` of velocity"
      }
      u_clamp_max: {
        type: double,
        default_value: .inf,
        description: "Upper output clamp."
      }
      u_clamp_min: {
        type: double,
        default_value: -.inf,
        description: "Lower output clamp."
      }
      antiwindup_strategy: {
        type: string,
        default_value: "legacy",
        read_only: true,
        description: "Specifies the anti-windup strategy. Options: 'back_calculation',
        'conditional_integration', 'legacy' or 'none'. Note that the 'back_calculation' strategy use the
        tracking_time_constant parameter to tune the anti-windup behavior.",
        validation: {
          one_of<>: [[
            "back_calculation",
            "conditional_integration",
            "legacy",
            "none"
          ]]
        }
      }
      tracking_time_constant: {
        type: double,
        default_value: 0.0,
        description: "Specifies the tracking time constant for the 'back_calculation' strategy. If
        set to 0.0 when this strategy is selected, a recommended default value will be applied."
      }
      error_deadband: {
        type: double,
        default_value: 0.0,
        description: "Is used to stop integration when the error is within the given range."
      }
  constraints:
    stopped_velocity_tolerance: {
      type: double,
      default_value: 0.01,
      description: "Velocity tolerance for at the end of the trajectory that indicates that controlled system is stopped.",
    }
    goal_time: {
      type: double,
      default_value: 0.0,
      description: "Time tolerance for achieving trajectory goal before or after commanded time.
        If set to zero, the controller will wait a potentially infinite amount of time.",
      validation: {
        gt_eq: [0.0],
      }
    }
    decelerate_on_cancel: {
      type: bool,
      default_value: false,
      description: "If true and each joints max_deceleration_on_cancel is greater than 0,
        decelerate to a stop when the request is canceled or the goal constraints are violated.
        Requires velocity state interface from all joints in the controller.",
      read_only: true,
    }
    __map_joints:
      trajectory: {
        type: double,
        default_value: 0.0,
        description: "Per-joint trajectory offset tolerance during movement.",
      }
      goal: {
        type: double,
        default_value: 0.0,
        description: "Per-joint trajectory offset tolerance at the goal position.",
      }
      max_deceleration_on_cancel: {
        type: double,
        default_value: 0.0,
        description: "Per-joint max acceleration used to calculate the stopping position when a request is canceled or preempted.",
        read_only: true,
        validation: {
          gt_eq: [0.0]
        }
      }
