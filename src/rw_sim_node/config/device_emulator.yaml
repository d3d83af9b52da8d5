# Emulated HIL device (rw_sim_node.device_emulator): a plant behind the UDP frame protocol
# of docs/hil.md. Addresses: the veth pair of rw_studies/scripts/hil_netns.sh (10.213.0.0/30).
plant: pendulum                     # pendulum | motorcycle
plant_config: ''                    # that plant's parameter file; '': its own (rw_sim_node/config/pendulum.yaml, motorcycle_plant.yaml)
sensor_rate_hz: 500.0               # sensor frames per second (the simulator's state rate)
physics_rate_hz: 1000.0             # plant steps per second (an integer multiple of sensor_rate_hz), as package://rw_sim_node/config/sim_node.yaml
command_timeout_s: 0.05             # no newer command for this long -> zero torque (25 periods: above the ~20-40 ms scheduling hiccups measured on the shared 2-core host, docs/hil.md)
device_host: 10.213.0.2             # this device binds here (inside its namespace)
device_port: 47100
bridge_host: 10.213.0.1             # sensor frames go here (the bridge node)
bridge_port: 47101
duration_s: 0.0                     # stop after this much plant time, s; 0 = until SIGTERM
start_on_first_command: false       # true: plant frozen at its initial state until the first valid command (bench armed)
overrun_resync_periods: 5.0         # behind schedule by more periods than this: count an overrun, restart the schedule
report_period_s: 1.0                # counters as JSON to stderr this often, s; 0 = only at exit

link_auth: auto                    # auto: frames signed (rw_contract.link_auth) when a key is set, and a key required
                                    #   when either address is not loopback; required | unsigned (only on a link no one else reaches)
link_key_file: ""                   # the link's key, shared with the bridge (python -m rw_contract.link_auth new FILE)

torque_limits:                      # the device's acceptance range; beyond it a command is a fault: zero torque
  reaction_wheel_n_m: 500.0         # above the paper's ~300 N m peak (Fig. 2)
  steer_n_m: 100.0
  drive_n_m: 2000.0

command_gate:                       # commands from the bridge's address only (rw_common.command_gate)
  sequence_window: 16               # a frame's sequence must be 1..16 after the last one taken
  resync_after: 3                   # this many consecutive frames outside the window move it there (a restarted bridge)
  rate_limit_hz: 2000.0             # most command frames a second (4 x the controller's rate); beyond: dropped unread
  burst: 50.0

impairment:                         # fault injection on the sensor frames the device sends
  delay_s: 0.0
  jitter_s: 0.0
  drop_fraction: 0.0
  seed: 1
