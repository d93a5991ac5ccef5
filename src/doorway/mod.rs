//! Doorway detection from the depth point cloud (Derry & Argall) and the assistance goal.
