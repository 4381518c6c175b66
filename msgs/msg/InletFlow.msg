# One inlet at the metrics' time (see SeparatorMetrics.inlets).
# Inlet name, as in the scene's [inlet.NAME].
string name
# Set points: inflow velocity in m/s, volume fractions, dispersed droplet diameter in m.
float64 velocity
float64 oil_fraction
float64 water_fraction
float64 gas_fraction
float64 droplet_diameter
# The scene's phases, and for each the mass that came in: in total since the start (kg per
# metre of depth) and per second since the previous metrics message (kg/s per metre).
string[] phases
float64[] mass
float64[] mass_flow
