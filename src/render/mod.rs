//! The 3D view (issue 4). So far its GPU-free base: how the shell turns and where the
//! pendulum hangs, computed from the simulation in the view's world frame.

pub mod geometry;
