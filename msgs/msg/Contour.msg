# One closed polygon around a bubble or droplet (a connected body of one dispersed phase).

# Id of the body: it keeps it from output to output while it lasts (the tracker matches bodies
# by the particles they hold) and is never given to another body.
uint32 id
# Name of the phase the body is made of, as in the scene file (e.g. "gas").
string phase
# Closed polygon, counter-clockwise, z = 0; the last point joins the first.
geometry_msgs/Point[] points
# Enclosed area in m^2 (2D).
float64 area
# Area centroid in m.
geometry_msgs/Point centroid
# Volume-weighted mean velocity of the body's particles in m/s.
geometry_msgs/Vector3 velocity
# Diameter of the circle of equal area in m.
float64 equivalent_diameter
# Perimeter of the equal-area circle over the polygon's perimeter (1 for a circle).
float64 circularity
