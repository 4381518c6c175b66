# One heater zone at the metrics' time (see SeparatorMetrics.heaters).
# Zone name, as in the scene's [heater.NAME].
string name
# Target of the last heater command (or the scene's start value) in K.
float64 set_point
# Temperature the zone holds now in K: it moves towards the set point at the ramp rate.
float64 temperature
# Heat flow from the zone into the fluid and solids in W per metre of depth (negative when
# the zone takes heat out).
float64 heat_flow
# Measured from the particles: the mean temperature of what the zone holds (its wall
# particles, or the wall midway between a side's fluid and its mirror images), and the
# mass-weighted mean temperature of the fluid and solid within a kernel support of it, in K
# (NaN where nothing is). The walls have no heat capacity: they hold the zone's temperature,
# and wall_temperature equals temperature. fluid_temperature is what a loop closes on.
float64 wall_temperature
float64 fluid_temperature
