# Sensor-level vehicle state: /vehicle/state, published by the plant (simulator or
# hardware driver). Only what real sensors on a motorcycle measure, so that a hardware
# driver can publish exactly this. The controller reads nothing else.
# Axes per REP-103: base_link x forward, y left, z up; world frame "odom" z up.

std_msgs/Header header              # stamp: measurement time; frame_id: base_link
uint64 sequence                     # +1 per published state, starting at 1
sensor_msgs/Imu imu                 # orientation: base_link attitude in odom (roll/pitch exact, yaw drifts on hardware);
                                    # angular_velocity: base_link frame, rad/s; linear_acceleration: specific force, base_link, m/s^2
sensor_msgs/JointState joints       # position/velocity of the joints below that the plant has (names are the constants)
float64 forward_speed_m_s           # speed over ground along the heading, m/s (wheel-speed or GNSS based)
uint8[] signature                   # rw_contract.message_auth: link id, stamp (us), HMAC-SHA256 tag, 3 zero bytes;
                                    # empty when the graph runs unsigned (message_key_file '')

string JOINT_STEER=steer                    # rad about the steering axis, positive left; rad/s
string JOINT_FRONT_WHEEL=front_wheel        # wheel spin angle rad / rate rad/s, positive rolling forward
string JOINT_REAR_WHEEL=rear_wheel          # as front_wheel
string JOINT_REACTION_WHEEL=reaction_wheel  # wheel angle / rate relative to base_link about +x, rad, rad/s
string JOINT_FORK=fork                      # fork travel along the steering axis, m, positive compressing; m/s
string JOINT_SWINGARM=swingarm              # swing-arm angle from its nominal (trim) position, rad, positive lifts the rear wheel; rad/s
