//! The 3D view: the rolling shell and the swinging pendulum on a ground plane with the
//! reference path, the trail and the desired position. GPU-free parts ([`geometry`],
//! [`mesh`], [`camera`], [`scene`]) are tested without a GPU; [`gpu`] draws them with wgpu
//! through egui's paint callback.

pub mod camera;
pub mod geometry;
pub mod gpu;
pub mod mesh;
pub mod scene;

/// The WGSL sources, as the renderer compiles them (the scene's shaders share
/// `globals.wgsl`).
pub mod shaders {
    const GLOBALS: &str = include_str!("shaders/globals.wgsl");

    pub fn mesh() -> String {
        [GLOBALS, include_str!("shaders/mesh.wgsl")].join("\n")
    }

    pub fn ground() -> String {
        [GLOBALS, include_str!("shaders/ground.wgsl")].join("\n")
    }

    pub fn line() -> String {
        [GLOBALS, include_str!("shaders/line.wgsl")].join("\n")
    }

    pub const COMPOSITE: &str = include_str!("shaders/composite.wgsl");

    /// Every shader, by name.
    pub fn all() -> [(&'static str, String); 4] {
        [
            ("mesh.wgsl", mesh()),
            ("ground.wgsl", ground()),
            ("line.wgsl", line()),
            ("composite.wgsl", COMPOSITE.to_string()),
        ]
    }
}
