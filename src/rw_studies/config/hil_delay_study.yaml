# Timing robustness over the HIL link (rw_studies.delay_study, make bench max_tolerated_delay_ms):
# the controller node, unchanged, against the bridge and the emulated device, with an added
# one-way delay on the command datagrams. This file: the paper's manoeuvre (section 3.3: 20 m/s,
# ramp steer to 0.8 deg in 4 s, moving roll reference of eq. 20) on the motorcycle plant;
# package://rw_studies/config/hil_delay_study_pendulum.yaml: the pendulum disturbance study of section 2.2.
plant: motorcycle
plant_config: package://rw_sim_node/config/motorcycle_plant_paper.yaml   # starts at 20 m/s upright; paper-like tyres, as the manoeuvre study
controller_config: package://rw_controller_node/config/controller_motorcycle.yaml   # the controller retuned for the motorcycle (docs/manoeuvre.md)
duration_s: 8.0                      # plant time per run, s (ramp 4 s + the turn)
controller_mode: moving_ref          # the paper's second run ("moving reference angle")
actuator_profile: paper              # actuator profile of package://rw_controller_node/config/controller.yaml
scenario: paper_ramp_steer           # package://rw_rider_node/config/scenarios.yaml; the rider node runs on the bridge's state stamps
device_physics_rate_hz: 500.0        # one RK4 step per 2 ms frame: at 1 kHz this 2-core host overran (docs/hil.md)
capsize_roll_rad: 1.2                # |roll| beyond this at any time = capsized (lying down is pi/2)
first_delay_ms: 10.0                 # coarse sweep of the injected one-way command delay: 0, then
coarse_steps: 5                      #   first_delay_ms doubling coarse_steps times (10 ... 160 ms)
refine_steps: 3                      # bisection steps between the largest pass and the smallest fail
jitter_fraction: 0.0                 # jitter = this fraction of the delay (uniform extra in [0, jitter])
drop_fraction: 0.0                   # command datagrams dropped, fraction
seed: 1
run_timeout_s: 120.0                 # wall-time bound of one run, s
