//! The SPIR-V build.rs compiled from `glsl/`, embedded in the binary. The
//! variants are listed once, in `variants.rs`; build.rs writes the table of
//! their SPIR-V (`mesh_spirv.rs`, in the same order) next to the modules.

// Also read by build.rs, which alone calls `MeshVariant::macros`.
#[allow(dead_code)]
#[rustfmt::skip]
mod variants;

use crate::scene::{Interpolation, Shading};
use variants::MESH_VARIANTS;

// `MESH_SPIRV[i]`: the (vertex, fragment) SPIR-V of `MESH_VARIANTS[i]`.
include!(concat!(env!("OUT_DIR"), "/mesh_spirv.rs"));

/// The (vertex, fragment) SPIR-V of the cost floor: transform only, one
/// constant colour (`glsl/floor.{vert,frag}`).
pub fn floor() -> (&'static [u8], &'static [u8]) {
    (
        include_bytes!(concat!(env!("OUT_DIR"), "/floor.vert.spv")),
        include_bytes!(concat!(env!("OUT_DIR"), "/floor.frag.spv")),
    )
}

/// The (vertex, fragment) SPIR-V of the multisample resolve: a triangle
/// over the viewport, each pixel the mean of its samples
/// (`glsl/resolve.{vert,frag}`).
pub fn resolve() -> (&'static [u8], &'static [u8]) {
    (
        include_bytes!(concat!(env!("OUT_DIR"), "/resolve.vert.spv")),
        include_bytes!(concat!(env!("OUT_DIR"), "/resolve.frag.spv")),
    )
}

/// The shadow pass's vertex SPIR-V (`glsl/shadow.vert`): depth only.
pub fn shadow() -> &'static [u8] {
    include_bytes!(concat!(env!("OUT_DIR"), "/shadow.vert.spv"))
}

fn shading_macro(shading: Shading) -> &'static str {
    match shading {
        Shading::Flat => "SHADING_FLAT",
        Shading::Gouraud => "SHADING_GOURAUD",
        Shading::Phong => "SHADING_PHONG",
    }
}

/// The (vertex, fragment) SPIR-V of the mesh shaders for one variant; a
/// ray-cast sphere is Phong-shaded with perspective-correct interpolation.
/// `ray_cast`: None for a mesh, Some(back) for a ray-cast sphere drawn
/// through its bound's front (false) or back (true) faces.
/// `advanced`: shadows fall on the draw or it traces rays (reflection,
/// refraction); a flat or Gouraud draw then carries its fragment's point
/// and normal (the SHADOWED variants). `traced`: it traces rays.
/// `mapped`: a texture map or vertex colours colour it (never a ray-cast
/// sphere).
pub fn mesh(
    shading: Shading,
    interpolation: Interpolation,
    ray_cast: Option<bool>,
    (advanced, traced): (bool, bool),
    mapped: bool,
) -> (&'static [u8], &'static [u8]) {
    MESH_SPIRV[variant(shading, interpolation, ray_cast, (advanced, traced), mapped)]
}

fn variant(
    shading: Shading,
    interpolation: Interpolation,
    ray_cast: Option<bool>,
    (advanced, traced): (bool, bool),
    mapped: bool,
) -> usize {
    let advanced = advanced || traced;
    let screen = interpolation == Interpolation::Screen;
    // Phong shading looks shadows up where it lights: no variant of its own.
    let shadowed = advanced && shading != Shading::Phong;
    MESH_VARIANTS
        .iter()
        .position(|v| {
            v.shading == shading_macro(shading)
                && v.screen == screen
                && v.ray_cast == ray_cast.is_some()
                && v.back == ray_cast.unwrap_or(false)
                && v.shadowed == shadowed
                && v.advanced == advanced
                && v.traced == traced
                && v.mapped == mapped
        })
        .unwrap_or_else(|| {
            panic!("no shader variant for {shading:?} {interpolation:?}, ray cast {ray_cast:?}, advanced {advanced}, traced {traced}, mapped {mapped}")
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pipeline_key_finds_its_variant_and_every_variant_is_used() {
        let mut used = vec![false; MESH_VARIANTS.len()];
        for shading in Shading::ALL {
            for interpolation in [Interpolation::Perspective, Interpolation::Screen] {
                for (advanced, traced) in [(false, false), (true, false), (true, true)] {
                    for mapped in [false, true] {
                        used[variant(shading, interpolation, None, (advanced, traced), mapped)] =
                            true;
                    }
                }
            }
        }
        for back in [false, true] {
            for (advanced, traced) in [(false, false), (true, false), (true, true)] {
                used[variant(
                    Shading::Phong,
                    Interpolation::Perspective,
                    Some(back),
                    (advanced, traced),
                    false,
                )] = true;
            }
        }
        assert!(used.iter().all(|u| *u), "{used:?}");
        for (vert, frag) in MESH_SPIRV {
            // SPIR-V's magic number, little-endian.
            assert_eq!(vert[..4], [0x03, 0x02, 0x23, 0x07]);
            assert_eq!(frag[..4], [0x03, 0x02, 0x23, 0x07]);
        }
    }
}
