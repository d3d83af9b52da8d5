# Rider node (rw_rider_node rider_node), ROS 2 parameter file:
#   the defaults of `ros2 run rw_rider_node rider_node` (found through the ament index); override them
#   with --ros-args -p NAME:=VALUE or --params-file FILE
# Every parameter is required here (no defaults in code); ranges are declared on the node.
/**:
  ros__parameters:
    use_sim_time: false                 # not needed: clock_source state or sim follows the plant's time itself
    clock_source: state                 # state: on the grid of /vehicle/state's stamps (signed with message_key_file; lock-step and realtime);
                                        # sim: of /clock (unsigned: its first publisher owns the schedule); wall: steady-clock ticks (not with use_sim_time)
    scenario: paper_ramp_steer          # a name in scenarios_path
    scenarios_path: package://rw_rider_node/config/scenarios.yaml
    source: scenario                    # scenario | external (/rider/steer_demand, std_msgs/Float64, rad)
    rate_hz: 500.0                      # /rider/command rate, Hz (controller_node rider_period_s = 1 / rate_hz): the control rate, so the
                                        # controller sees the demand as the in-process studies do (a 100 Hz staircase costs the throw 30 % peak power)
    lead_s: 0.002                       # publish at clock t the demand for t + lead_s (stamped t + lead_s), s: one rider period (1 / rate_hz),
                                        # so a lock-step state's rider command is there before the state; 0: at t. Must be 0 with source external
    await_subscribers: 1                # matched /rider/command subscriptions before the first one (the controller; the graph adds the recorder)
    startup_timeout_s: 60.0             # wall time to wait for them, s
    clock_mode: lockstep                # clock_source state or sim: the plant's (lockstep: reliable; realtime, the HIL bridge: best-effort); the graph sets it
    clock_window_s: 0.1                 # clock_source state or sim: a reading is taken only up to this far after the last one taken (s of plant time):
                                        # one forged far ahead once moved the next publication there and silenced the rider
    clock_resync_after: 3               # consecutive rider periods outside that window that move it (a restarted plant counting from 0), logged
    clock_restart_silence_s: 0.5        # clock_source state or sim: after this long (wall s) without the owner's readings, a new publisher whose first reading was
                                        # within clock_window_s of 0 (a run's start) takes /clock over (a plant restarted in a new process); as the controller's restart_silence_s
    peer_timeout_s: 10.0                # clock_source state or sim: no reading from its owner for this long (wall s; before the first startup_timeout_s more) -> exit 3
    executor: single_threaded           # the only one (docs/interfaces.md, "Executors")
    message_key_file: ''                # the graph's signing key (docs/interfaces.md, "Signed messages"); '': unsigned
