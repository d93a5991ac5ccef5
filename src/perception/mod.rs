//! Perception: rolling occupancy grid, inflated costmap, features d_l, d_f, d_r.
