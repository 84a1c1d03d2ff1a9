// The compiled variants of glsl/mesh.{vert,frag}, listed once: build.rs
// `include!`s this file to compile each, and `shaders` to find each one's
// SPIR-V. Plain data, no imports, so both can read it.

/// One variant: the macros it is compiled with, and the SPIR-V file stem.
pub struct MeshVariant {
    /// `mesh_NAME.{vert,frag}.spv` in OUT_DIR.
    pub name: &'static str,
    /// SHADING_FLAT | SHADING_GOURAUD | SHADING_PHONG.
    pub shading: &'static str,
    /// INTERP_SCREEN: screen-linear (the lecture's scan-line) interpolation.
    pub screen: bool,
    /// RAY_CAST: a sphere found per pixel inside its bounding polyhedron.
    pub ray_cast: bool,
    /// RAY_CAST_BACK: the polyhedron's back faces are drawn, for a bound the
    /// near or far plane cuts; the depth written may then be nearer.
    pub back: bool,
    /// SHADOWED: lit per vertex with shadows looked up per fragment (flat
    /// and Gouraud; Phong looks them up where it lights).
    pub shadowed: bool,
    /// ADVANCED: shadows compiled in (the lecture's "Advanced Shading").
    /// Without it the shaders have none of their code, which drivers would
    /// otherwise parse and optimise away at every pipeline (on lavapipe a
    /// frame's pipeline took 73-108 ms with it, against 4-5 ms without).
    pub advanced: bool,
    /// TRACED: reflection and refraction compiled in too (with ADVANCED).
    pub traced: bool,
    /// MAPPED: texture maps and vertex colours compiled in (not for
    /// ray-cast spheres, which have neither): without it a pipeline of
    /// neither parses none of their code (on lavapipe the pipelines of
    /// several-lights.toml took 9.9 ms with it, against 6.7 without).
    pub mapped: bool,
}

impl MeshVariant {
    /// The preprocessor macros build.rs defines for this variant.
    pub fn macros(&self) -> Vec<&'static str> {
        let mut m = vec![self.shading];
        if self.screen {
            m.push("INTERP_SCREEN");
        }
        if self.ray_cast {
            m.push("RAY_CAST");
        }
        if self.back {
            m.push("RAY_CAST_BACK");
        }
        if self.shadowed {
            m.push("SHADOWED");
        }
        if self.advanced {
            m.push("ADVANCED");
        }
        if self.traced {
            m.push("TRACED");
        }
        if self.mapped {
            m.push("MAPPED");
        }
        m
    }
}

pub const MESH_VARIANTS: &[MeshVariant] = &[
    MeshVariant { name: "flat", shading: "SHADING_FLAT", screen: false, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "gouraud", shading: "SHADING_GOURAUD", screen: false, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "flat_screen", shading: "SHADING_FLAT", screen: true, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "gouraud_screen", shading: "SHADING_GOURAUD", screen: true, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "phong", shading: "SHADING_PHONG", screen: false, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "phong_screen", shading: "SHADING_PHONG", screen: true, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "phong_ray_cast", shading: "SHADING_PHONG", screen: false, ray_cast: true, back: false, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "phong_ray_cast_back", shading: "SHADING_PHONG", screen: false, ray_cast: true, back: true, shadowed: false, advanced: false, traced: false, mapped: false },
    MeshVariant { name: "phong_advanced", shading: "SHADING_PHONG", screen: false, ray_cast: false, back: false, shadowed: false, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "phong_screen_advanced", shading: "SHADING_PHONG", screen: true, ray_cast: false, back: false, shadowed: false, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "phong_ray_cast_advanced", shading: "SHADING_PHONG", screen: false, ray_cast: true, back: false, shadowed: false, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "phong_ray_cast_back_advanced", shading: "SHADING_PHONG", screen: false, ray_cast: true, back: true, shadowed: false, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "phong_traced", shading: "SHADING_PHONG", screen: false, ray_cast: false, back: false, shadowed: false, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "phong_screen_traced", shading: "SHADING_PHONG", screen: true, ray_cast: false, back: false, shadowed: false, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "phong_ray_cast_traced", shading: "SHADING_PHONG", screen: false, ray_cast: true, back: false, shadowed: false, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "phong_ray_cast_back_traced", shading: "SHADING_PHONG", screen: false, ray_cast: true, back: true, shadowed: false, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "flat_shadowed", shading: "SHADING_FLAT", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "gouraud_shadowed", shading: "SHADING_GOURAUD", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "flat_screen_shadowed", shading: "SHADING_FLAT", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "gouraud_screen_shadowed", shading: "SHADING_GOURAUD", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: false },
    MeshVariant { name: "flat_shadowed_traced", shading: "SHADING_FLAT", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "gouraud_shadowed_traced", shading: "SHADING_GOURAUD", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "flat_screen_shadowed_traced", shading: "SHADING_FLAT", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "gouraud_screen_shadowed_traced", shading: "SHADING_GOURAUD", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: false },
    MeshVariant { name: "flat_mapped", shading: "SHADING_FLAT", screen: false, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: true },
    MeshVariant { name: "gouraud_mapped", shading: "SHADING_GOURAUD", screen: false, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: true },
    MeshVariant { name: "flat_screen_mapped", shading: "SHADING_FLAT", screen: true, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: true },
    MeshVariant { name: "gouraud_screen_mapped", shading: "SHADING_GOURAUD", screen: true, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: true },
    MeshVariant { name: "phong_mapped", shading: "SHADING_PHONG", screen: false, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: true },
    MeshVariant { name: "phong_screen_mapped", shading: "SHADING_PHONG", screen: true, ray_cast: false, back: false, shadowed: false, advanced: false, traced: false, mapped: true },
    MeshVariant { name: "phong_advanced_mapped", shading: "SHADING_PHONG", screen: false, ray_cast: false, back: false, shadowed: false, advanced: true, traced: false, mapped: true },
    MeshVariant { name: "phong_screen_advanced_mapped", shading: "SHADING_PHONG", screen: true, ray_cast: false, back: false, shadowed: false, advanced: true, traced: false, mapped: true },
    MeshVariant { name: "phong_traced_mapped", shading: "SHADING_PHONG", screen: false, ray_cast: false, back: false, shadowed: false, advanced: true, traced: true, mapped: true },
    MeshVariant { name: "phong_screen_traced_mapped", shading: "SHADING_PHONG", screen: true, ray_cast: false, back: false, shadowed: false, advanced: true, traced: true, mapped: true },
    MeshVariant { name: "flat_shadowed_mapped", shading: "SHADING_FLAT", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: true },
    MeshVariant { name: "gouraud_shadowed_mapped", shading: "SHADING_GOURAUD", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: true },
    MeshVariant { name: "flat_screen_shadowed_mapped", shading: "SHADING_FLAT", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: true },
    MeshVariant { name: "gouraud_screen_shadowed_mapped", shading: "SHADING_GOURAUD", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: false, mapped: true },
    MeshVariant { name: "flat_shadowed_traced_mapped", shading: "SHADING_FLAT", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: true },
    MeshVariant { name: "gouraud_shadowed_traced_mapped", shading: "SHADING_GOURAUD", screen: false, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: true },
    MeshVariant { name: "flat_screen_shadowed_traced_mapped", shading: "SHADING_FLAT", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: true },
    MeshVariant { name: "gouraud_screen_shadowed_traced_mapped", shading: "SHADING_GOURAUD", screen: true, ray_cast: false, back: false, shadowed: true, advanced: true, traced: true, mapped: true },
];
