# Actuator command: /actuator/command, published by rw_controller_node (default 500 Hz),
# consumed by the plant (simulator or hardware driver).
# Axes per REP-103: base_link x forward, y left, z up.

std_msgs/Header header              # stamp: time the command was computed; frame_id: base_link
uint64 sequence                     # +1 per command from this publisher, starting at 1
uint64 state_sequence               # VehicleState.sequence this command answers (lock-step matching)
float64 reaction_wheel_torque_n_m   # motor torque on the reaction wheel about base_link +x; the body receives the opposite
float64 steer_torque_n_m            # torque on the front frame about the steering axis; positive turns left
float64 drive_torque_n_m            # torque on the rear wheel about its axle; positive drives forward
uint8[] signature                   # rw_contract.message_auth: link id, stamp (us), HMAC-SHA256 tag, 3 zero bytes;
                                    # empty when the graph runs unsigned (message_key_file '')
