# Spectrum of one accelerometer channel over a sliding window.

# stamp: time of the last sample in the analysed window.
# frame_id: the sensor location, e.g. "floor/mid".
std_msgs/Header header

# Stream the spectrum was computed from: "measured" or "sim".
string source

# Test-layout channel number (1..39) and its vehicle axis ("x", "y" or "z").
uint16 channel
string axis

# Analysis band of the spectrum, e.g. "low" or "high" (analysis_node's band names):
# /analysis/spectrum carries every band, and a reader keeps the one it shows.
string band

# Length of the analysed window (s) and frequency spacing of the lines (Hz).
float64 window_length
float64 frequency_resolution

# Mean vehicle speed over the window (m/s); NaN when no odometry was received.
float64 speed

# True when the lines below were decimated for viewers (peak-preserving).
bool decimated

# Line frequencies (Hz), Welch power spectral density ((m/s^2)^2/Hz) and
# single-sided amplitude spectrum (m/s^2) at each line.
float32[] frequencies
float32[] psd
float32[] amplitude

# Dominant frequency (Hz, sub-bin interpolated) and its amplitude (m/s^2).
float64 dominant_frequency
float64 dominant_amplitude

# Excitation wavelength lambda = speed / dominant_frequency (m); NaN without speed.
float64 wavelength

# RMS acceleration over the window (m/s^2).
float64 rms
