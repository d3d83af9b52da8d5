# Controller sensor-state watchdog (rw_controller_node.watchdog). Ages on a steady clock.
deadline_s: 0.05               # newest plausible /vehicle/state older than this -> FAULT_STALE_STATE (25 periods at 500 Hz; above measured host hiccups)
ramp_time_s: 0.1               # torques ramp linearly from their value at the fault onset to zero in this time
quaternion_norm_tolerance: 0.01   # | |q| - 1 | above this -> implausible attitude
max_body_rate_rad_s: 20.0      # |(p, q, r)| above this cannot be a motorcycle body (IMU full scale ~ 35 rad/s)
max_specific_force_m_s2: 160.0 # |specific force| above 16 g: beyond a typical IMU range
max_joint_speed_rad_s: 20000.0 # |joint rate| above this: the paper's wheel reaches ~7.2e3 rad/s (eq. 16)
max_forward_speed_m_s: 100.0   # |forward speed| above 360 km/h
sequence_window: 100           # a state is taken only numbered within this many after the last taken (0.2 s at 500 Hz): one numbered 2^64-1 locks nothing out
resync_after: 3                # this many consecutive states outside the window move it there (a plant that jumped), logged
restart_silence_s: 0.5         # a state numbered 1 starts a new run (a restarted plant) only after this long without states, s: one forged state 1 resets nothing
stamp_span_s: 0.5              # a state stamped more than this after the newest taken is refused (the sequence window lets a stream skip 100 states, 0.2 s at 500 Hz): one stamped 1e5 s ahead locks nothing out, nor gives the controller a 1e5 s step
