# Metrics of the whole swarm at one control step (the paper's section 5.1).
# Published by metrics_node on /swarm/metrics, one message per step.

# stamp: sample time of the poses the metrics were computed from
# (simulated time in lockstep, wall time on live robots). frame_id: the world frame.
std_msgs/Header header

# Number of robots N in the swarm [count].
uint32 num_robots

# Strategy of the controller's decision at this step (from its SwitchingString):
# "clf", "clf_ca", "clf_track", "clf_predictive" or "sa".
string strategy

# Cluster ratio kappa = N_c / N, eq. 26; robots closer than 4 r are adjacent
# [dimensionless, 1/N .. 1].
float64 kappa

# Dispersion delta = sum_i |p_i - p_bar|^2 / (4 r^2), eq. 27 [dimensionless].
float64 delta

# Modified dispersion delta~ = sum_i |p_i - p_bar|^2 / d_bar^2, eq. 28 [dimensionless].
float64 delta_tilde

# Error eta = |delta~ - delta*| / delta* * 100, eq. 29 [percent].
float64 eta

# Optimal dispersion delta*(N) of N unit-diameter pennies [dimensionless].
float64 delta_star

# V as the controller computed it for this step (SwitchingString.v): eq. 8, 14, 19 or
# 24; NaN for "sa".
# Unit: m^2 for eq. 8 and 14; eq. 19 adds m^2 terms for pairs at d >= d_bar and
# dimensionless terms for pairs at d < d_bar.
float64 v

# V-dot = sum_i sigma_i g_i as the controller computed it (SwitchingString.v_dot);
# NaN for "sa".
# Unit: the unit of V per second.
float64 v_dot

# Smallest centre-to-centre distance over all pairs [m].
float64 min_distance

# Number of pairs closer than 2 r, i.e. overlapping bodies [count].
uint32 collisions
