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
# Heater zones, in name order.
HeaterZone[] heaters
# Inlets, in name order.
InletFlow[] inlets
# Outlets, in name order.
OutletFlow[] outlets
