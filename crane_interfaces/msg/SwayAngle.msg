# Rope angles from the vertical (the load's sway), as the sway sensor reports them.
#
# A camera-like sensor samples at its frame rate and reports each sample after its
# latency; between samples it repeats the last one, and it can lose its target. `status`
# and `age` let a consumer tell a fresh, valid measurement from a held or lost one. The
# header stamp is the control step the reading belongs to; the sample itself was taken
# at stamp - age. On `sway_angle_true` (the simulator's ground truth, never for control)
# every reading is FRESH with age 0.

# A new sample, first reported at this step.
uint8 STATUS_FRESH=0
# The previous sample repeated (no new frame since).
uint8 STATUS_HELD=1
# The target is not seen: the angles and rates are NaN.
uint8 STATUS_LOST=2

std_msgs/Header header

# Rope angle in the x-z plane [rad], + when the load is at +x of the suspension point
# (Theta in Raubar and Vrancic 2012).
float64 trolley_angle
# Rate of trolley_angle [rad/s].
float64 trolley_rate
# Rope angle in the y-z plane [rad], + when the load is at +y of the suspension point.
float64 gantry_angle
# Rate of gantry_angle [rad/s].
float64 gantry_rate
# STATUS_FRESH, STATUS_HELD or STATUS_LOST.
uint8 status
# Age of the sample at the header stamp [s]: the sensor's latency plus the time it has
# been held.
float64 age
