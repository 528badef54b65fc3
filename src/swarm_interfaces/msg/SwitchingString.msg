# One decision of the central controller: the switching string Sigma (the paper's eq. 25
# and Figure 4b). Published by controller_node on /swarm/switching_string, one per step.

# stamp: sample time of the poses the decision was computed from. frame_id: unused.
std_msgs/Header header

# Strategy that made this decision: "clf", "clf_ca", "clf_track", "clf_predictive" or
# "sa".
string strategy

# sigma_i for robot i = 0 .. N-1: false = mode 0 (rotate in place),
# true = mode 1 (roto-translate on a circle) [bit].
bool[] modes

# Per-robot coefficient g_i of V-dot = sum_i sigma_i g_i (eq. 11, 15, 22-23): the value
# the sign rule tested. NaN for robots not decided (stale pose) and for "sa".
# Unit: the unit of V per second.
float64[] g

# Control Lyapunov function V of the strategy at these poses, over the robots decided
# (eq. 8, 14, 19 or 24); NaN for "sa" and when no decision could be made.
# Unit: as in SwarmMetrics.v.
float64 v

# V-dot = sum_i sigma_i g_i under this string (eq. 25, the value the controller
# minimised); NaN for "sa" and when no decision could be made.
# Unit: the unit of V per second.
float64 v_dot

# Indices of the robots whose pose was missing or older than the timeout at this
# decision; they were sent mode 0 (and, while stale_obstacle_timeout allows, their last
# pose was an obstacle for the collision shield).
uint32[] stale

# Indices of the robots the law put in mode 1 and the collision shield turned to mode 0,
# because their move would have brought a pair closer than d_safe within the period.
uint32[] demoted

# Wall time the controller spent computing this decision [s].
float64 compute_time
