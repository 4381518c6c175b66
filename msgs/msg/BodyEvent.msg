# A coalescence or a breakup of bubbles or droplets, seen by the body tracker between two
# contour outputs; header.stamp is the sim time of the later one. Ids are Contour ids.

std_msgs/Header header
# "coalescence" (several bodies became one) or "breakup" (one body became several).
string kind
# Name of the phase the bodies are made of, as in the scene file (e.g. "gas").
string phase
# Ids before, ascending: the bodies that merged, or the one that broke up.
uint32[] before
# Ids after, ascending: the merged body (it keeps the oldest id before), or the pieces (the
# largest keeps the id of the body that broke up; the others get new ids).
uint32[] after
