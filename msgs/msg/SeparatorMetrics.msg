# Metrics of the simulated vessel at one simulation time (header.stamp): one numeric field
# each, so that plot tools can show them, and one named sub-message per heater zone, inlet
# and outlet, so that a plot picks one by name, e.g. in Foxglove
# /bubbly/metrics.heaters[:]{name=="bottom"}.heat_flow. NaN where a metric has nothing to
# measure.
std_msgs/Header header

# Dispersed bodies (bubbles and droplets) found by the contour analysis.
uint32 body_count
# Equivalent diameter of the largest body in m.
float64 largest_body_diameter
# Area-weighted mean vertical velocity of all bodies in m/s (positive up).
float64 mean_rise_velocity
# Largest vertical velocity of any body in m/s.
float64 max_rise_velocity
# Area-weighted mean height of the bodies' centroids in m.
float64 dispersed_centroid_height
# Smallest circularity of any body.
float64 min_circularity
# Height the heaviest phase would fill if it lay flat (its area over the domain width) in m.
float64 heavy_phase_level

# Whole-domain diagnostics.
float64 kinetic_energy
float64 max_speed
float64 max_density_error
float64 total_mass

# Heat (NaN without [heat] in the scene).
# Sum of mass times specific enthalpy over the fluid and solid particles in J per metre of
# depth (latent heat included).
float64 thermal_energy
# Mass of the solid (not yet melted) particles in kg per metre of depth.
float64 solid_mass
# Solid mass over the solid mass at the start (NaN when the scene starts without solids).
float64 solid_fraction
# Liquid fraction times mass, summed over the phases that melt, in kg per metre of depth:
# it grows smoothly while the solid melts (a solid particle turns fluid only when fully
# melted).
float64 melted_mass
# The separator (NaN, or 0 for the counts, without [separator] in the scene; docs/node.md
# defines each). Levels in the settling section in m from its floor, flat-equivalent: the height
# the water's area (for the liquid level, the water's and oil's) would fill over the
# section's length.
float64 water_level
float64 liquid_level
float64 oil_layer_thickness
# Volume fractions: oil in the water layer (below the water level), water in the oil layer
# (between the levels), gas below the liquid level (the holdup).
float64 oil_in_water
float64 water_in_oil
float64 gas_holdup
# Oil that left through the oil outlet over oil that came in, since the start.
float64 separation_efficiency
# Volume fraction of water in the oil outlet's flow, of oil in the water outlet's, since
# the previous metrics message.
float64 oil_outlet_water_cut
float64 water_outlet_oil_cut
# Dispersed bodies of each role in the settling section (narrower than the liquid is
# deep): count and Sauter mean diameter d32 = sum d^3 / sum d^2 over their equivalent
# diameters, in m.
uint32 oil_droplet_count
float64 oil_droplet_d32
uint32 water_droplet_count
float64 water_droplet_d32
uint32 gas_bubble_count
float64 gas_bubble_d32
# Liquid volume in the settling section over the liquid volume flowing out through all
# outlets, in s.
float64 residence_time
# The scene's phases, and for each the mass flow in through all inlets and out through all
# outlets since the previous metrics message, in kg/s per metre (with or without
# [separator]; NaN in the first message, empty without openings).
string[] phases
float64[] mass_flow_in
float64[] mass_flow_out
# Heater zones, in name order.
HeaterZone[] heaters
# Inlets, in name order.
InletFlow[] inlets
# Outlets, in name order.
OutletFlow[] outlets
