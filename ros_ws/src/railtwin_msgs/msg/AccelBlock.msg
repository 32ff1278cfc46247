# A block of consecutive accelerometer samples from one sensor location.
#
# One message carries many samples because one message per sample is far beyond
# what a ROS 2 subscriber can take at 2 kHz x 39 channels. Consecutive blocks of a
# stream are contiguous: the next block's first_sample_index equals this one's
# first_sample_index + number of samples, so a consumer detects every lost or
# repeated block exactly.

# stamp: time of the first sample in the block.
# frame_id: the sensor location of the test layout, e.g. "bogie1/axle1", "floor/mid".
std_msgs/Header header

# Sampling rate of the stream (Hz).
float64 sample_rate

# Index of the first sample of this block since the stream started (samples).
uint64 first_sample_index

# Test-layout channel number (1..39) of each column.
uint16[] channels

# Vehicle axis of each column: "x" longitudinal, "y" lateral, "z" vertical (REP 103:
# x forward, y left, z up).
string[] axes

# Layout channels of this location that this stream does not carry: not modelled
# by the twin, or absent from the recording. Never filled with invented samples.
uint16[] unavailable_channels

# Acceleration (m/s^2), float32, sample-major (interleaved):
# samples[i * len(channels) + j] is sample i of column j.
float32[] samples
