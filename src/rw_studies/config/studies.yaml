# In-process studies of rw_studies.paper: what each runs and at which rates.

pendulum:                       # paper §2.2, Fig. 2
  plant_config: package://rw_sim_node/config/pendulum.yaml
  controller_config: package://rw_controller_node/config/controller.yaml
  scenario: pendulum_hold       # package://rw_rider_node/config/scenarios.yaml: no steer, no speed
  duration_s: 10.0              # the paper's Fig. 2 spans 10 s
  physics_dt_s: 0.001           # RK4 step, s
  control_dt_s: 0.002           # 500 Hz, the controller node's default rate
  controller_backend: compiled  # compiled: RollController's generated C (rw_controller_node.compiled_controller), same outputs to rounding | python

manoeuvre:                      # paper §3.3, Figs. 4-9: every controller mode on the 12-DOF motorcycle (docs/manoeuvre.md)
  plant_config: package://rw_sim_node/config/motorcycle_plant.yaml
  vehicle_config: package://rw_description/config/vehicle/rsv1000_class_paper_tyres.yaml   # the paper-like tyres, the linear reference (docs/tyre_choice.md)
  controller_config: package://rw_controller_node/config/controller_motorcycle.yaml   # the paper's poles (linearly stable in this turn on these tyres) and the motorcycle's throw
  scenario: paper_ramp_steer    # 20 m/s, steer ramp to 0.8 deg in 4 s
  duration_s: 12.0              # 10 s as the paper, plus 2 s of the settled turn
  physics_dt_s: 0.001           # the plant's 1 kHz RK4 step
  control_dt_s: 0.002           # 500 Hz
  controller_backend: compiled

manoeuvre_retuned:              # "report separately what a retuned pole set gives": controller_motorcycle_retuned.yaml (the paper's pattern halved)
  plant_config: package://rw_sim_node/config/motorcycle_plant.yaml
  vehicle_config: package://rw_description/config/vehicle/rsv1000_class_paper_tyres.yaml
  controller_config: package://rw_controller_node/config/controller_motorcycle_retuned.yaml
  scenario: paper_ramp_steer
  duration_s: 12.0
  physics_dt_s: 0.001
  control_dt_s: 0.002
  controller_backend: compiled

manoeuvre_sensitivity:          # closed-loop linearisation about the 0.8 deg turn, the paper's law varied one knob at a time
  momentum_pole: [-6.0, -2.0, -1.0, -0.5]       # real pole of the sigma chain, complex pair -6 +/- 5.29i kept, 1/s
  reference_tau_s: [0.005, 0.02, 0.1, 1.0]      # moving_ref lag with the paper's poles, s
  steer_pid_scale: [0.1, 0.3, 1.0, 3.0]         # all steer PID gains x this (zero_ref, paper's poles)
  pattern_scale: [0.25, 0.5, 1.0, 2.0]          # the paper's pole pattern time-scaled (zero_ref)

manoeuvre_countersteer:         # the throw's steer shaping (docs/throw.md), motorcycle tuning, primary run's plant
  countersteer_gain: [0.0, 1.5, 2.0, 2.25, 2.5, 2.75]   # x the kinematic inverse lean-per-steer
  steer_scale: [0.5, 1.0, 1.0, 1.5]                     # the scenario's steer angle x this
  ramp_time_scale: [1.0, 0.5, 2.0, 1.0]                 # its ramp duration x this (2 s, 4 s, 8 s ramps)

turn_pendulum:                  # §3.3 reduction of a steady turn to the pendulum: every mode, throw design case
  plant_config: package://rw_sim_node/config/pendulum_turn.yaml
  controller_config: package://rw_controller_node/config/controller.yaml
  scenario: paper_ramp_steer
  duration_s: 10.0
  physics_dt_s: 0.001
  control_dt_s: 0.002
  controller_backend: compiled

retuned_poles:                  # "report separately what a retuned pole set gives": the paper's pattern halved, 1/s
  poles_real: [-3.0, -3.0, -3.0]
  poles_imag: [0.0, 2.645, -2.645]    # the paper's pole pattern (-6 +/- 5.29i) scaled by 1/2
