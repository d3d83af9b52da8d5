# Controller status: /controller/status, published by rw_controller_node with every
# ActuatorCommand. Symbols follow the paper (eq. numbers in docs/derivation.md).

std_msgs/Header header
uint64 state_sequence               # VehicleState.sequence the command answered
string mode                         # zero_ref | moving_ref | moving_ref_throw | gain_scheduled | safe
uint8 throw_phase                   # one of THROW_*
uint8 THROW_INACTIVE=0              # mode has no throw, or no turn demanded
uint8 THROW_OPEN_LOOP=1             # open-loop torque sequence tipping the vehicle toward the new lean
uint8 THROW_BLEND=2                 # handing over to closed loop
uint8 THROW_CLOSED_LOOP=3           # closed-loop control after a throw
float64 roll_rad                    # measured roll x1
float64 roll_reference_rad          # moving roll reference of eq. (20); 0 in zero_ref
float64[3] sigma                    # sigma_1..3 of eq. (11): N m s, N m, N m/s
float64 virtual_input               # u of eqs. (12)-(14), N m/s^2
float64 reaction_wheel_torque_demand_n_m   # torque of eq. (13) before actuator limits
float64 reaction_wheel_torque_n_m          # torque sent, after actuator limits
float64 steer_torque_n_m
float64 drive_torque_n_m
float64 reaction_wheel_speed_rad_s  # measured wheel speed relative to the body
float64 reaction_wheel_power_w      # torque sent times wheel speed, W
uint32 faults                       # bit set of FAULT_*
uint32 FAULT_TORQUE_LIMIT=1
uint32 FAULT_SLEW_LIMIT=2
uint32 FAULT_POWER_LIMIT=4
uint32 FAULT_WHEEL_SPEED_LIMIT=8
uint32 FAULT_SINGULAR=16            # |roll| near pi/2 where L_g L_f^2 h -> 0
uint32 FAULT_STALE_STATE=32
uint32 FAULT_IMPLAUSIBLE_STATE=64
uint32 FAULT_STALE_RIDER=128
uint32 FAULT_NONFINITE_INPUT=256
uint32 FAULT_RIDER_STAMP=512        # a rider command stamped in the future or too long ago was refused
string fault_text                   # human-readable reason for the current faults
uint64 rejected_messages            # input messages refused so far (non-finite, implausible, out of order, stamp, signature)
