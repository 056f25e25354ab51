controller_manager:
  update_rate: {
    type: int,
    default_value: 100,
    read_only: true,
    description: "The frequency of controller manager's real-time update loop. This loop reads states from hardware, updates controllers and writes commands to hardware.",
    validation: {
      gt<>: 0,
    }
  }

  enforce_command_limits: {
    type: bool,
    default_value: false,
    read_only: true,
    description: "If true, the controller manager will enforce command limits defined in the robot description. If false, no limits will be enforced. If true, when the command is outside the limits, the command is clamped to be within the limits depending on the type of configured joint limits defined in the robot description. If the command is within the limits, the command is passed through without any changes.",
  }

  handle_exceptions: {
    type: bool,
    default_value: true,
    read_only: true,
    description: "If true, the controller manager will catch exceptions thrown during the different operations of controllers and hardware components. If false, exceptions will propagate up and will cause the controller manager to crash.",
  }

  hardware_components_initial_state:
    unconfigured: {
      type: string_array,
      default_value: [],
      description: "Defines which hardware components will be only loaded when controller manager is started. These hardware components will need to be configured and activated manually or via a hardware spawner.",
      validation: {
        unique<>: null,
      }
    }

    inactive: {
      type: string_array,
      default_value: [],
      description: "Defines which hardware components will be configured when controller manager is started. These hardware components will need to be activated manually or via a hardware spawner.",
      validation: {
        unique<>: null,
      }
    }

    shutdown_on_initial_state_failure: {
      type: bool,
      default_value: true,
      read_only: true,
      description: "Specifies whether the controller manager should shut down if setting the desired initial state fails during startup.",
    }

  defaults:
    switch_controller:
      strictness: {
        type: string,
        default_value: "best_effort",
        description: "The default switch controller strategy. This strategy is used when no strategy is specified in the switch_controller service call.",
        validation: {
          not_empty<>: null,
          one_of<>: [[
            "strict",
            "best_effort",
          ]],
        }
      }

    allow_controller_activation_with_inactive_hardware: {
      type: bool,
      default_value: false,
      read_only: true,
      description: "If true, controllers are allowed to claim resources from inactive hardware components. If false, controllers can only claim resources from active hardware components. \
      However, it is not recommended to set this parameter to true for the safety reasons with the hardware and unexpected movement, this is purely added for backward compatibility.",
    }

    deactivate_controllers_on_hardware_self_deactivate: {
      type: bool,
      default_value: true,
      read_only: true,
      description: "If set to true, when a hardware component returns DEACTIVATE on the write cycle, controllers using those interfaces will be deactivated. When set to false, controllers using \
      those interfaces will continue to run. It is not recommended to set this parameter to false for safety reasons with hardware. This will be the default behaviour of the controller \
      manager and this parameter will be removed in future releases. Please use with caution.",
    }

  diagnostics:
    threshold:
      controller_manager:
        periodicity:
          mean_error:
            warn: {
              type: double,
              default_value: 5.0,
              description: "The warning threshold for the mean error of the controller manager's periodicity in Hz. If the mean error exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 10.0,
              description: "The error threshold for the mean error of the controller manager's periodicity in Hz. If the mean error exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
          standard_deviation:
            warn: {
              type: double,
              default_value: 5.0,
              description: "The warning threshold for the standard deviation of the controller manager's periodicity in Hz. If the standard deviation exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 10.0,
              description: "The error threshold for the standard deviation of the controller manager's periodicity in Hz. If the standard deviation exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
      controllers:
        periodicity:
          mean_error:
            warn: {
              type: double,
              default_value: 5.0,
              description: "The warning threshold for the mean error of the controller update loop in Hz. If the mean error exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 10.0,
              description: "The error threshold for the mean error of the controller update loop in Hz. If the mean error exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
          standard_deviation:
            warn: {
              type: double,
              default_value: 5.0,
              description: "The warning threshold for the standard deviation of the controller update loop in Hz. If the standard deviation exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 10.0,
              description: "The error threshold for the standard deviation of the controller update loop in Hz. If the standard deviation exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
        execution_time:
          mean_error:
            warn: {
              type: double,
              default_value: 1000.0,
              description: "The warning threshold for the mean error of the controller's update cycle execution time in microseconds. If the mean error exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 2000.0,
              description: "The error threshold for the mean error of the controller's update cycle execution time in microseconds. If the mean error exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
          standard_deviation:
            warn: {
              type: double,
              default_value: 100.0,
              description: "The warning threshold for the standard deviation of the controller's update cycle execution time in microseconds. If the standard deviation exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 200.0,
              description: "The error threshold for the standard deviation of the controller's update cycle execution time in microseconds. If the standard deviation exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
      hardware_components:
        periodicity:
          mean_error:
            warn: {
              type: double,
              default_value: 5.0,
              description: "The warning threshold for the mean error of the hardware component's read/write loop in Hz. If the mean error exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 10.0,
              description: "The error threshold for the mean error of the hardware component's read/write loop in Hz. If the mean error exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
          standard_deviation:
            warn: {
              type: double,
              default_value: 5.0,
              description: "The warning threshold for the standard deviation of the hardware component's read/write loop in Hz. If the standard deviation exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 10.0,
              description: "The error threshold for the standard deviation of the hardware component's read/write loop in Hz. If the standard deviation exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
        execution_time:
          mean_error:
            warn: {
              type: double,
              default_value: 1000.0,
              description: "The warning threshold for the mean error of the hardware component's read/write cycle execution time in microseconds. If the mean error exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 2000.0,
              description: "The error threshold for the mean error of the hardware component's read/write cycle execution time in microseconds. If the mean error exceeds this threshold, a error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
          standard_deviation:
            warn: {
              type: double,
              default_value: 100.0,
              description: "The warning threshold for the standard deviation of the hardware component's read/write cycle execution time in microseconds. If the standard deviation exceeds this threshold, a warning diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
            error: {
              type: double,
              default_value: 200.0,
              description: "The error threshold for the standard deviation of the hardware component's update cycle execution time in microseconds. If the standard deviation exceeds this threshold, an error diagnostic will be published.",
              validation: {
                gt<>: 0.0,
              }
            }
  overruns:
    print_warnings: {
      type: bool,
      description: "If true, the controller manager will print a warning message to the console if an overrun is detected in its real-time loop (``read``, ``update`` and ``write``). By default, it is set to true, except when used with ``use_sim_time`` parameter set to true.",
    }
