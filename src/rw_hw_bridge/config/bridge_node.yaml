# HIL bridge node (rw_hw_bridge.bridge_node): UDP frames of docs/hil.md <-> the plant topic
# contract. Addresses: a device on this host by default; a bench sets its own (rw_studies.hil_run
# passes the veth pair of rw_studies/scripts/hil_netns.sh, 10.213.0.0/30).
/**:
  ros__parameters:
    device_host: 127.0.0.1           # the device's address (rw_sim_node/config/device_emulator.yaml device_host)
    device_port: 47100
    bridge_host: 127.0.0.1           # this bridge binds here (device_emulator.yaml bridge_host)
    bridge_port: 47101
    publish_clock: true              # /clock from device time, as the simulator (graphs on sim time run unchanged)
    command_timeout_s: 0.05          # no command for 25 controller periods (500 Hz) -> zero torque (above measured host hiccups);
                                     # a command answering a state published longer ago is refused
    sensor_timeout_s: 0.05           # no sensor frame for 25 device periods -> device silent, commands replaced by zero
    watchdog_period_s: 0.005         # stale check and zero-torque resend period
    diagnostics_period_s: 1.0        # /diagnostics counters
    limit_reaction_wheel_n_m: 500.0  # as the device's torque_limits: beyond them a command is a fault, zero torque is forwarded
    limit_steer_n_m: 100.0
    limit_drive_n_m: 2000.0
    sequence_window: 16              # command and sensor frame numbers accepted after the last one (rw_contract.windows)
    sequence_resync_after: 3         # consecutive numbers outside the window that move it there (logged)
    command_rate_limit_hz: 2000.0    # /actuator/command per second from one publisher (4 x the controller's); beyond: dropped undecoded (after their signature check, when signed)
    command_burst: 50.0
    link_auth: auto                  # auto: signed frames when a key is set, a key required off loopback; required | unsigned
    link_key_file: ""                # the link's key, the device's link_key_file (python -m rw_contract.link_auth new FILE)
    executor: single_threaded        # the only one: inputs are taken with their publishers' GIDs
    message_key_file: ''             # the graph's signing key (docs/interfaces.md, "Signed messages"); '': unsigned
    realtime_priority: 50               # SCHED_FIFO priority of the loop thread, 1-98 (the hardware driver); 0: default scheduler.
                                        # Without the privilege (CAP_SYS_NICE / rtprio limit) the node warns and runs on (docs/architecture.md)
    cpu_affinity: ""                    # CPUs to run on, e.g. "1" or "0,1"; "": all (rw_studies.graph pins the loop nodes apart)
    middleware_priority: 45             # SCHED_FIFO priority of the other (DDS) threads, below realtime_priority; 0: default scheduler
    report_path: ""                  # JSON counters at exit; "" for none
    inject_delay_s: 0.0              # fault injection on the command datagrams (docs/hil.md)
    inject_jitter_s: 0.0
    inject_drop_fraction: 0.0
    inject_seed: 1
