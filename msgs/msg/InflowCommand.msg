# Sets the inflow. header.stamp is the simulation time it applies at; a zero stamp applies at
# the next step.
std_msgs/Header header
# Inlet, as named in the scene file.
string inlet
# Inflow velocity in m/s, normal to the inlet, >= 0.
float64 velocity
# Volume fractions of the inflowing phases, each in [0, 1], summing to 1.
float64 oil_fraction
float64 water_fraction
float64 gas_fraction
# Diameter of the dispersed droplets or bubbles in the inflow in m, > 0.
float64 droplet_diameter
