# State of the solver and the outcome of the last command received.
std_msgs/Header header

uint8 HEALTH_RUNNING=0
uint8 HEALTH_FINISHED=1
uint8 HEALTH_FAILED=2

# Steps taken (advection steps with numerics.scheme = "dual_time").
uint64 step
# Acoustic sub-steps of the dual-criteria scheme since the run started, a resumed run's
# earlier parts included, as step (0 with the predictor-corrector).
uint64 acoustic_substeps
# Simulation time in s (also in header.stamp).
float64 sim_time
# Length of the last step in s.
float64 dt
# The limit that set dt: "acoustic", "advection" (the dual-criteria scheme's flow limit),
# "gravity", "surface_tension", "viscosity", "diffusion", or "target" when the step was
# shortened to land on a time ("" before the first step).
string dt_limit
# Simulated seconds per wall-clock second, averaged over windows of at least 0.5 s.
float64 real_time_factor
# One of HEALTH_*.
uint8 health
# Why the run failed (empty while running).
string health_detail

# Topic of the last command received ("" before the first).
string last_command_topic
bool last_command_accepted
# Why it was rejected, or when it applies.
string last_command_detail
