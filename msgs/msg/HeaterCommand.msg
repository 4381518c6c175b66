# Sets a heater zone's temperature. header.stamp is the simulation time it applies at;
# a zero stamp applies at the next step.
std_msgs/Header header
# Heater zone, as named in the scene file.
string zone
# Target temperature in K.
float64 temperature
# Ramp towards the target in K/s; 0 ramps at the zone's max_ramp_rate (at once only where that is inf).
float64 ramp_rate
