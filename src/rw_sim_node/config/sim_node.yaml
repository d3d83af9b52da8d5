# Simulator node (rw_sim_node sim_node), ROS 2 parameter file:
#   the defaults of `ros2 run rw_sim_node sim_node` (found through the ament index); override them
#   with --ros-args -p NAME:=VALUE or --params-file FILE
# Every parameter is required here (no defaults in code); ranges are declared on the node.
/**:
  ros__parameters:
    plant: pendulum                     # motorcycle | pendulum
    plant_config: ''                    # the plant's YAML; '': the plant's own (pendulum.yaml, motorcycle_plant.yaml of rw_sim_node/config)
    clock_mode: lockstep                # lockstep | realtime
    physics_rate_hz: 1000.0             # physics steps per second of plant time
    control_rate_hz: 500.0              # /vehicle/state, /vehicle/ground_truth and /clock rate
    duration_s: 10.0                    # plant time to run, s (0: until SIGINT)
    lockstep_timeout_s: 2.0             # wall time to wait for the command answering a state, s
    command_timeout_s: 0.05             # plant time without a newer command -> zero torque, s (25 periods at 500 Hz, as package://rw_hw_bridge/config/bridge_node.yaml)
    limit_reaction_wheel_n_m: 500.0     # |command| beyond these is implausible: a fault, zero torque on every axis, N m
    limit_steer_n_m: 100.0              #   (as package://rw_hw_bridge/config/bridge_node.yaml; above what the controller's actuator profiles send)
    limit_drive_n_m: 2000.0             #   (speed PI output_limit 1500 N m, package://rw_controller_node/config/controller.yaml)
    # One owner of the actuators (rw_common.command_gate): the first publisher whose command passed
    command_window: 16                  # a command's sequence must be 1..16 after the last one taken
    command_resync_after: 3             # this many consecutive commands outside the window move it there (logged)
    command_rate_limit_hz: 2000.0       # per source, of plant time: 4 x control_rate_hz; beyond it commands are dropped undecoded (after their signature check, when signed)
    command_burst: 50.0                 # commands a source may send at once above that rate
    command_stamp_tolerance_s: 0.01     # a command stamped further ahead of plant time is refused, s (older than command_timeout_s: too)
    peer_timeout_s: 10.0                # lock-step: no command of the owner for this long (wall s) -> give up, exit 3
    startup_timeout_s: 60.0             # wall time to wait for the graph at start, s
    startup_settle_s: 0.5               # wall time for discovery to settle once matched, s
    # subscriptions to wait for before t = 0, "topic=count,...": matched for this node's own
    # topics (/clock, /vehicle/state, /vehicle/ground_truth), graph-wide for others.
    # rw_studies.graph sets it from the nodes it starts (rider: /clock; recorder: every topic).
    await_subscribers: "/vehicle/state=1"
    busy_wait_s: 0.0002                 # realtime: busy-wait this close to each period start, s (2 cores: keep small)
    executor: single_threaded           # the only one: inputs are taken with their publishers' GIDs
    message_key_file: ''                # the graph's signing key (docs/interfaces.md, "Signed messages"); '': unsigned
    realtime_priority: 50               # SCHED_FIFO priority of the loop thread, 1-98 (the loop that paces the plant); 0: default scheduler.
                                        # Without the privilege (CAP_SYS_NICE / rtprio limit) the node warns and runs on (docs/architecture.md)
    cpu_affinity: ""                    # CPUs to run on, e.g. "1" or "0,1"; "": all (rw_studies.graph pins the loop nodes apart)
    middleware_priority: 45             # SCHED_FIFO priority of the other (DDS) threads, below realtime_priority; 0: default scheduler
    progress_period_s: 1.0              # plant time between progress lines, s (0: none)
    stats_path: ""                      # JSON run statistics (timeouts, realtime factor, jitter); "" for none
    tf_rate_hz: 50.0                    # /tf (odom -> base_link, joint transforms) per s of plant time; 0: off (needs tf2_msgs)
    joint_states_rate_hz: 50.0          # /joint_states per s of plant time; 0: off
