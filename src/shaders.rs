//! The SPIR-V build.rs compiled from `glsl/`, embedded in the binary.

use crate::scene::{Interpolation, Shading};

macro_rules! spv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

/// The (vertex, fragment) SPIR-V of a ray-cast sphere: Phong shading's vertex
/// shader, and a fragment shader that finds the sphere under each pixel.
pub fn ray_cast_sphere() -> (&'static [u8], &'static [u8]) {
    (
        spv!("mesh_phong_ray_cast.vert"),
        spv!("mesh_phong_ray_cast.frag"),
    )
}

/// The (vertex, fragment) SPIR-V of the mesh shaders for one variant.
pub fn mesh(shading: Shading, interpolation: Interpolation) -> (&'static [u8], &'static [u8]) {
    use Interpolation::{Perspective as P, Screen as S};
    match (shading, interpolation) {
        (Shading::Flat, P) => (spv!("mesh_flat.vert"), spv!("mesh_flat.frag")),
        (Shading::Gouraud, P) => (spv!("mesh_gouraud.vert"), spv!("mesh_gouraud.frag")),
        (Shading::Phong, P) => (spv!("mesh_phong.vert"), spv!("mesh_phong.frag")),
        (Shading::Flat, S) => (spv!("mesh_flat_screen.vert"), spv!("mesh_flat_screen.frag")),
        (Shading::Gouraud, S) => (
            spv!("mesh_gouraud_screen.vert"),
            spv!("mesh_gouraud_screen.frag"),
        ),
        (Shading::Phong, S) => (
            spv!("mesh_phong_screen.vert"),
            spv!("mesh_phong_screen.frag"),
        ),
    }
}
