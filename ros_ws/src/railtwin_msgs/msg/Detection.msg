# A finding of the signature detectors: what excites the vibration, or which
# resonance amplifies it.

# Kinds of finding.
uint8 KIND_WHEEL_ECCENTRICITY = 1   # first wheel order dominant, wavelength = rolling circumference
uint8 KIND_WHEEL_POLYGON = 2        # wheel order n > 1
uint8 KIND_PERIODIC_TRACK = 3       # wavelength matches a track spacing (ribs, beams, sleepers, joints)
uint8 KIND_RESONANCE = 4            # an excitation line crossing a natural frequency, amplified
uint8 KIND_FIXED_BAND = 5           # speed-independent band at the axle boxes (P2, 20-100 Hz)

# Life cycle of a finding (with hysteresis, so that it does not chatter).
uint8 STATE_ACTIVE = 1
uint8 STATE_CLEARED = 2

# stamp: time of the evidence that produced or updated this finding.
std_msgs/Header header

uint8 kind
string kind_name                    # e.g. "wheel_eccentricity"
string label                        # what it is about, e.g. "order 1", "ribs (1.6 m)"; with source and
                                    # kind it identifies the finding across updates
uint8 state
string source                       # "measured" or "sim"

float64 frequency                   # Hz, at the latest evidence
float64 wavelength                  # m; NaN when not speed-related
float64 order                       # wheel order (excitations per wheel revolution); NaN when not a wheel order
float64 speed_min                   # m/s, lowest speed with evidence
float64 speed_max                   # m/s, highest speed with evidence
uint16[] channels                   # test-layout channels carrying the signature
float64 confidence                  # 0..1
uint32 evidence_windows             # analysis windows supporting the finding

# For KIND_RESONANCE: the twin's mode that is crossed (kind from the modal
# vocabulary, e.g. "carbody_bounce") and its natural frequency (Hz).
string mode_kind
float64 mode_frequency

# One human-readable sentence.
string summary
