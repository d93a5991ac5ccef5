//! The front depth camera (Kinect v1-like): an organised 3-D point cloud from the 2.5-D scene.
