//! The local planner (move_base role): dynamic-window rollouts on the costmap.
