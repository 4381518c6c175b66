# One outlet at the metrics' time (see SeparatorMetrics.outlets).
# Outlet name, as in the scene's [outlet.NAME].
string name
# "valve" or "pressure".
string control
# A valve's opening in [0, 1] and the flow rate it lets through, opening times
# max_flow_rate, in m^2/s; NaN for a pressure outlet.
float64 opening
float64 flow_rate
# A pressure outlet's pressure in Pa; NaN for a valve.
float64 pressure
# The scene's phases, and for each the mass that left: in total since the start (kg per
# metre of depth) and per second since the previous metrics message (kg/s per metre).
string[] phases
float64[] mass
float64[] mass_flow
# Of mass, the mass of particles that came in through an inlet (kg per metre of depth): the
# fluid the scene started with is not in it.
float64[] fed_mass
