# Rider demand: /rider/command, published by rw_rider_node (100 Hz).
# Axes per REP-103: base_link x forward, y left, z up.

std_msgs/Header header              # stamp: time of the demand; frame_id: base_link
float64 steer_angle_demand_rad      # steer angle about the steering axis; positive turns the front wheel left
float64 speed_demand_m_s            # forward speed demand (>= 0)
bool steer_torque_direct            # true: apply steer_torque_demand_n_m instead of the steer-angle PID
float64 steer_torque_demand_n_m     # rider torque about the steering axis; positive turns left
string scenario                     # name of the scenario that produced this demand
uint8[] signature                   # rw_contract.message_auth: link id, stamp (us), HMAC-SHA256 tag, 3 zero bytes;
                                    # empty when the graph runs unsigned (message_key_file '')
