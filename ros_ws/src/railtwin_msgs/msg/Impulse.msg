# A blow found at a bogie or an axle box: a burst far above the vibration around it
# (a wheel landing after lift-off, a guide or stable wheel striking its rail, a joint or a
# finger plate). One message per blow, grouped over the locations that felt it.

# stamp: time of the largest sample; frame_id: the location where the blow stood out most.
std_msgs/Header header

string source                       # "measured" or "sim"
uint16 channel                      # test-layout channel of the largest sample
string axis                         # "x", "y" or "z" (REP 103: x forward, y left, z up)
string kind                         # what the axis says it was, in words

float64 peak                        # m/s^2, the high-passed sample at the peak (signed)
float64 crest                       # |peak| over the background RMS
float64 duration                    # s, first to last sample over the threshold
float64 distance                    # m along the run (odometry); NaN without odometry
float64 speed                       # m/s then; NaN without odometry

string[] seen_at                    # every location that felt it, the header's first

# One human-readable sentence.
string summary
