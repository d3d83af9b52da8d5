# Controller node (rw_controller_node controller_node), ROS 2 parameter file:
#   the defaults of `ros2 run rw_controller_node controller_node` (found through the ament index); override them
#   with --ros-args -p NAME:=VALUE or --params-file FILE
# Every parameter is required here (no defaults in code); ranges are declared on the node.
/**:
  ros__parameters:
    # Lock-step answers each state (stamps come from the state); realtime ticks on the host's
    # steady clock, as on hardware, whatever this says (it sets the clock of the node's logs).
    use_sim_time: false
    controller_config: package://rw_controller_node/config/controller.yaml   # RollController parameters (law, limits, PIDs)
    mode: moving_ref_throw              # zero_ref | moving_ref | moving_ref_throw | gain_scheduled
    actuator_profile: ""                # "" = the profile chosen in controller_config
    controller_backend: python          # python: RollController, the reference (as on hardware) | compiled: its generated twin, one C call
                                        # a step, the same outputs to rounding (RollController, said once on stderr, without the library)
    clock_mode: lockstep                # lockstep: answer every state; realtime: tick at control_rate_hz (steady clock)
    control_rate_hz: 500.0              # realtime-mode controller rate, Hz
    rider_period_s: 0.002               # 1 / rider_node rate_hz: lock-step rider matching, s
    rider_timeout_s: 1.0                # lock-step: wall time to wait for the rider's command, s
    rider_stamp_future_s: 0.1           # a rider command stamped further ahead of the newest state is refused, s (> lead_s + a rider period)
    rider_stamp_max_age_s: 1.0          # ... or stamped longer before it, s
    peer_timeout_s: 10.0                # lock-step: no state for this long (wall s; before the first one startup_timeout_s more) -> give up, exit 3
    rider_buffer_depth: 16              # rider commands held by stamp (the rider publishes lead_s ahead): more than lead_s / rider_period_s + 2
    watchdog_config: package://rw_controller_node/config/state_watchdog.yaml   # stale / implausible state watchdog (deadline, ramp, bounds)
    rider_max_steer_angle_rad: 1.0      # |rider steer demand| beyond this is clamped and flagged, rad (past any steering lock)
    rider_max_speed_m_s: 100.0          # rider speed demand clamped to [0, this], m/s (as max_forward_speed_m_s of the watchdog)
    rider_max_steer_torque_n_m: 100.0   # |rider steer torque demand| clamped to this, N m (the steer torque limit of package://rw_sim_node/config/sim_node.yaml)
    await_subscribers: 1                # matched /actuator/command subscriptions before the first one (the simulator; the graph adds the recorder)
    startup_timeout_s: 60.0             # wall time to wait for them, s
    executor: single_threaded           # the only one: inputs are taken with their publishers' GIDs
    message_key_file: ''                # the graph's signing key (docs/interfaces.md, "Signed messages"); '': unsigned
    realtime_priority: 49               # SCHED_FIFO priority of the loop thread, 1-98 (below the simulator, which paces it); 0: default scheduler.
                                        # Without the privilege (CAP_SYS_NICE / rtprio limit) the node warns and runs on (docs/architecture.md)
    cpu_affinity: ""                    # CPUs to run on, e.g. "1" or "0,1"; "": all (rw_studies.graph pins the loop nodes apart)
    middleware_priority: 44             # SCHED_FIFO priority of the other (DDS) threads, below realtime_priority; 0: default scheduler
