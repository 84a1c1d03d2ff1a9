//! The CPU reference's reflection and refraction: one bounce, as
//! `super::optics` defines it, against the scene's triangles
//! (`Occluders::all`), a hit lit with the normal interpolated there. A
//! plane is a thin sheet; any other mesh is a solid whose exits are the
//! next hits of its own triangles. Rays see only the objects drawn in their
//! own viewport, as on the GPU.

use glam::DVec3;

use super::lighting::{safe_normalize, shade_lit_seen, LightModel};
use super::occluders::Occluders;
use super::optics;
use crate::scene::camera::Lens;
use crate::scene::{MeshSource, Scene};

pub struct Traced<'a> {
    scene: &'a Scene,
    everything: Occluders,
    shadows: Option<&'a Occluders>,
    /// Per object: its lights, and the viewport it is drawn in.
    models: Vec<LightModel>,
    viewports: Vec<[u32; 4]>,
}

impl<'a> Traced<'a> {
    pub fn new(
        scene: &'a Scene,
        meshes: &[crate::mesh::Mesh],
        shadows: Option<&'a Occluders>,
    ) -> Traced<'a> {
        let all = LightModel::of(scene);
        Traced {
            scene,
            everything: Occluders::all(scene, meshes),
            shadows,
            models: scene
                .objects
                .iter()
                .map(|o| LightModel {
                    lights: all.lights[o.light_range(all.lights.len())].to_vec(),
                    ..all.clone()
                })
                .collect(),
            viewports: scene
                .objects
                .iter()
                .map(|o| o.viewport_in(scene.output.width, scene.output.height))
                .collect(),
        }
    }

    /// Object `i`'s colour at eye-space `p` (unit normal `n`), `lit` its
    /// lit colour there: with its material's shares of what the mirror and
    /// refracted rays of the view ray see.
    pub fn color(&self, i: usize, p: DVec3, n: DVec3, lit: DVec3) -> DVec3 {
        let o = &self.scene.objects[i];
        let view = match self.scene.camera.lens {
            Lens::Orthographic { .. } => -DVec3::Z,
            Lens::Perspective { .. } => safe_normalize(p),
        };
        optics::combine(
            &o.material,
            lit,
            || self.seen(p, optics::mirror(view, n), i),
            || {
                if matches!(o.mesh, MeshSource::Plane { .. }) {
                    return self.seen(p, view, i);
                }
                let exit = |origin: DVec3, dir: DVec3| {
                    self.everything
                        .nearest(origin, dir, t_min(origin), &|k| k == i)
                        .map(|h| (h.point, h.normal))
                };
                match optics::through_solid(p, n, view, o.material.ior, &exit) {
                    Some((q, out)) => self.seen(q, out, i),
                    None => DVec3::ZERO,
                }
            },
        )
    }

    /// What a ray from eye-space `origin` along unit `dir` sees: the
    /// nearest object but `skip` in `skip`'s viewport, lit there as seen
    /// along the ray (with its shadows), or the environment.
    fn seen(&self, origin: DVec3, dir: DVec3, skip: usize) -> DVec3 {
        let viewport = self.viewports[skip];
        let keep = |k: usize| k != skip && self.viewports[k] == viewport;
        let Some(hit) = self.everything.nearest(origin, dir, t_min(origin), &keep) else {
            return self.scene.environment_seen(dir);
        };
        let o = &self.scene.objects[hit.object];
        let lit = |light: &crate::light::EyeLight| {
            !o.receive_shadows
                || !self
                    .shadows
                    .is_some_and(|s| s.block(hit.point, light, t_min(hit.point)))
        };
        shade_lit_seen(
            &self.models[hit.object],
            &o.material,
            o.model,
            hit.point,
            hit.normal,
            -dir,
            &lit,
        )
    }
}

/// Hits nearer a ray's origin than this are the surface it leaves.
fn t_min(origin: DVec3) -> f64 {
    1e-9 * (1.0 + origin.length())
}
