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
# What it delivered since its fractions or droplet diameter were last set (or since the
# start): the window's length in s, and the volume fractions of what came in over it (each
# phase's mass over its rest density; NaN for a role the inlet lacks or before anything came
# in). A change takes effect at the side: the droplets already coming in finish coming in.
float64 delivered_window
float64 delivered_oil_fraction
float64 delivered_water_fraction
float64 delivered_gas_fraction
