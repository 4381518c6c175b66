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
