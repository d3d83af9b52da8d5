# The node graph of the stack: one description, read by `python -m rw_studies.graph` (make demo),
# the HIL runs (python -m rw_studies.hil_run) and `ros2 launch rw_studies demo.launch.py`.
#
# `plant` is the one value that swaps simulation for hardware: it picks the process that owns the
# actuators and publishes the vehicle state (the plant topics, docs/interfaces.md). The controller
# follows it: its clock_mode is the plant's ($clock_mode: lockstep only against a lock-step
# simulator; hardware runs realtime), and its code and parameter file do not change.
# Per run: `python -m rw_studies.graph --plant hil`, `ros2 launch rw_studies demo.launch.py plant:=hil`.
#
# `parameters` are `-p` overrides of each node's installed defaults; `$name` is a value of the run:
# vehicle, plant_config and controller_config (of `vehicles`), mode, scenario, clock_mode,
# duration_s, bag_name, bag_dir, stats_path, message_key_file (the graph's signing key, shared by
# the nodes on the command path; docs/interfaces.md, "Signed messages"). `runs_if: NAME` starts the node only when that value
# is not empty. `loop: true` marks the paced nodes that rw_studies.graph --scheduling pins to CPUs.
# `wired_by` names parameters that a node's `subscribes` follow, which a run's overrides may not change.
# `role`: plant and control nodes end the run when they die; a recording node's loss is reported.
plant: sim

plants:
  sim:                               # the simulator (rw_sim_node): the vehicle model in process
    package: rw_sim_node
    executable: sim_node
    clock_modes: [lockstep, realtime]   # the first is the default
    loop: true
    awaits_graph: true               # waits for every subscription of the graph before t = 0
    subscribes: [/actuator/command]
    parameters: {plant: $vehicle, plant_config: $plant_config, clock_mode: $clock_mode,
                 duration_s: $duration_s, stats_path: $stats_path, message_key_file: $message_key_file}
  hil:                               # the HIL bridge (rw_hw_bridge): a device behind versioned UDP frames
    package: rw_hw_bridge
    executable: bridge_node
    clock_modes: [realtime]          # hardware never waits for the controller
    loop: true
    awaits_graph: false
    subscribes: [/actuator/command]
    parameters: {message_key_file: $message_key_file}   # the device is the vehicle (rw_studies.hil_run's, or real)

vehicles:                            # each vehicle's plant file and controller file
  pendulum:                          # the reaction-wheel pendulum of the paper's section 2
    plant_config: package://rw_sim_node/config/pendulum.yaml
    controller_config: package://rw_controller_node/config/controller.yaml
  motorcycle:                        # the 12-DOF motorcycle on the paper-like tyres, with the controller
    plant_config: package://rw_sim_node/config/motorcycle_plant_paper.yaml        # retuned for it
    controller_config: package://rw_controller_node/config/controller_motorcycle.yaml   # (docs/manoeuvre.md)

nodes:                               # the rest of the graph, the same whatever the plant
  controller_node:
    package: rw_controller_node
    executable: controller_node
    role: control
    loop: true
    subscribes: [/vehicle/state, /rider/command]
    awaits_readers_of: /actuator/command     # its await_subscribers: the graph's readers of its commands
    parameters: {mode: $mode, controller_config: $controller_config, clock_mode: $clock_mode,
                 message_key_file: $message_key_file,
                 use_sim_time: false}        # its timers run on the host's clock, as against hardware
  rider_node:
    package: rw_rider_node
    executable: rider_node
    role: control
    runs_if: scenario
    subscribes: [/vehicle/state]     # its clock: the plant's signed state stamps (clock_source state)
    wired_by: [clock_source]         # which the subscriptions above follow: a --param may not change it
    awaits_readers_of: /rider/command
    parameters: {scenario: $scenario, clock_mode: $clock_mode,   # the state's QoS is the plant's
                 clock_source: state, message_key_file: $message_key_file}
  recorder:
    package: rw_bag
    executable: recorder
    role: recording
    runs_if: bag_name
    subscribes: [/clock, /vehicle/state, /vehicle/ground_truth, /actuator/command, /controller/status,
                 /rider/command]
    parameters: {bag_name: $bag_name, output_dir: $bag_dir}

stop_on_recorder_loss: false         # true: a recorder that dies ends the run too
