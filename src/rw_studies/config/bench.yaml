# Timing benchmarks of `make bench` (rw_studies.bench) -> output_path. Each entry of the
# registry reads its own section; other developers add sections for their entries.

output_path: results/bench/bench.json

plant:                          # plant_realtime_factor, plant_only_realtime_factor (compiled and Pinocchio backends), plant_step_over_aba
  study: manoeuvre              # the README's primary manoeuvre, as rw_studies/config/studies.yaml runs it (plant, vehicle, controller, 500 Hz, 12 s)
  repeats: 5                    # rounds of the manoeuvre per backend, each variant once a round (interleaved); the median CPU time is reported
  step_samples: 2000            # plant steps (and bare pin.aba calls) timed per repeat
  standstill_heavier_main_body: 1.1   # standstill check repeated with the main body this much heavier (margin of the wheel-spin mode)
  integrators:                  # step cost and error reported for each; the plant's configured one is the headline
    rk4: true
    rk2: true
    rk3: true
    semi_implicit_euler: true

loop_instructions:              # loop_instructions_per_period: the closed loop's cost, load-free (rw_studies.loop_instructions; needs valgrind)
  study: manoeuvre              # the same manoeuvre as plant_realtime_factor
  short_s: 0.2                  # simulated s of the short run (its start-up cancels the long run's)
  long_s: 4.2                   # simulated s of the long run: (long - short) / control period = 2000 periods counted
  controller_backends: [compiled, python]   # the headline first

integrator_error:               # rw_sim_node.plant_reference: fixed step vs DOP853 (also tests/test_motorcycle.py)
  speed_m_s: 20.0               # settled straight run at the paper's speed
  roll_rate_rad_s: 0.2          # perturbation added to it
  steer_rate_rad_s: 0.5
  fork_rate_m_s: 0.1
  reaction_wheel_n_m: 20.0      # torques held over the horizon
  steer_n_m: 2.0
  horizon_s: 0.5
  rtol: 1.0e-10                 # reference tolerance (rtol 1e-10)
  atol: 1.0e-10

analysis:                       # analysis_60s_bag_s: rw_bag analyze of one bag (rw_bag.benchmark)
  source: graph                 # graph: record the full node graph | synthetic: rw_bag.synth (real types, rates) | bag
  bag: ""                       # the bag analysed when source is bag
  duration_s: 60.0              # plant time recorded (graph) or synthesised, s
  graph:                        # the graph run recorded (lockstep)
    vehicle: motorcycle
    mode: moving_ref_throw
    scenario: paper_ramp_steer  # the paper's manoeuvre; after its 10 s the demand holds
    timeout_s: 1200.0           # wall-time limit of the graph run, s
  repeats: 3                    # analyses timed; the median is reported
  workers: 0                    # decoding processes (0: one per CPU)

hil:                            # max_tolerated_delay_ms: rw_studies.delay_study over the HIL link (docs/hil.md)
  study_config: package://rw_studies/config/hil_delay_study.yaml                    # headline: the paper's manoeuvre on the motorcycle
  pendulum_study_config: package://rw_studies/config/hil_delay_study_pendulum.yaml  # beside it: the pendulum disturbance study (section 2.2)
  output_dir: results/hil       # per-delay rows (HIL and in-process) and run logs

graph:                          # graph_lockstep_realtime_factor, realtime_jitter_p50/p99_ms, deadline_misses: rw_studies.graph_bench
  vehicle: motorcycle            # the four-process graph as make demo runs it (1 kHz physics, 500 Hz control: package://rw_sim_node/config/sim_node.yaml)
  mode: moving_ref_throw
  scenario: paper_ramp_steer    # held at its final demand after its 10 s
  record: true                  # with the recorder (all topics into a bag in the temp dir)
  lockstep_duration_s: 10.0     # plant time of the lock-step run, s
  realtime_duration_s: 60.0     # wall time of the realtime run, s
  timeout_s: 900.0              # wall-time limit of each run, s

message_auth:                   # message_sign_*_us, message_verify_*_us: signing a state and a command (rw_contract.message_auth)
  messages: 2000                # messages signed and checked per round
  repeats: 5                    # rounds; the median CPU time is reported
