# All bubble and droplet contours at one simulation time (header.stamp).
std_msgs/Header header
Contour[] contours
