# Lockstep pacing: grants the node to advance to this simulation time, then publish and wait.
std_msgs/Header header
# Simulation time in s to advance to (the last step is shortened to land on it).
float64 until
