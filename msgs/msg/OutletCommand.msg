# Sets an outlet. header.stamp is the simulation time it applies at; a zero stamp applies at
# the next step.
std_msgs/Header header

# What value sets: a valve's opening in [0, 1], a valve's flow rate in m^2/s (volume per
# metre of depth, in [0, max_flow_rate]: the opening becomes flow_rate / max_flow_rate), or
# a pressure outlet's pressure in Pa.
uint8 OPENING=0
uint8 FLOW_RATE=1
uint8 PRESSURE=2

# Outlet, as named in the scene file.
string outlet
# One of the constants above.
uint8 mode
float64 value
