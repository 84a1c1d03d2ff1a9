//! Reflection and refraction on the GPU (issue 17): the `ray-cast` method.
//! A fragment of a reflecting or refracting material traces its mirror and
//! refracted rays against the exact shapes of the scene's objects, which
//! must all be built-in spheres and planes (not subdivided), and lights
//! the nearest hit with that object's material, as `reference::optics`
//! and the analytic reference do in f64 (`glsl/optics.glsl`).
//!
//! Not yet built: cube maps and planar mirrors for scenes of other meshes,
//! environment images. A scene that needs them is refused with its reason.

use glam::DMat4;

use crate::error::{Error, Result};
use crate::scene::{MeshSource, Scene, SpecularModel};

/// Most objects the `Traced` uniforms of `glsl/optics.glsl` hold.
pub const MAX_TRACED: usize = 64;

/// Bytes of the `Traced` uniforms: the environment and its image's size,
/// then `MAX_TRACED` objects of 144 bytes.
pub const GPU_BYTES: usize = 32 + 144 * MAX_TRACED;

/// Whether some object reflects or refracts.
pub fn any(scene: &Scene) -> bool {
    scene
        .objects
        .iter()
        .any(|o| o.material.reflect > 0.0 || o.material.refract > 0.0)
}

/// Refuses a scene with reflection or refraction that the GPU cannot trace:
/// an object not a built-in sphere or plane, or too many objects. (Flat
/// and Gouraud objects are lit per vertex and trace their rays per
/// fragment.)
pub fn check(scene: &Scene) -> Result<()> {
    if !any(scene) {
        return Ok(());
    }
    if scene.objects.len() > MAX_TRACED {
        return Err(Error::input(
            scene.objects[MAX_TRACED].at.clone(),
            format!("reflection and refraction are ray-cast among at most {MAX_TRACED} objects"),
        ));
    }
    for (i, o) in scene.objects.iter().enumerate() {
        let shape = matches!(o.mesh, MeshSource::Sphere { .. } | MeshSource::Plane { .. })
            && o.subdivide == 0
            && o.simplify.is_none();
        if !shape {
            return Err(Error::input(
                o.at.clone(),
                format!(
                    "object {}: reflection and refraction are ray-cast against built-in spheres and \
                     planes only (cube maps and planar mirrors are not built yet); this object is {}",
                    i + 1,
                    o.mesh.describe()
                ),
            ));
        }
    }
    Ok(())
}

/// The environment image `glsl/optics.glsl` reads, where a scene reflects
/// or refracts: width, height and RGBA texels (none: empty).
pub fn environment_texels(scene: &Scene) -> (u32, u32, &[u8]) {
    match &scene.environment_image {
        Some(image) if any(scene) => (image.width, image.height, &image.rgba),
        _ => (0, 0, &[]),
    }
}

/// `Traced` of `glsl/optics.glsl`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuTraced {
    eye_to_object: [f32; 16],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    emission: [f32; 4],
    lights: [u32; 4],
}

/// The `Traced` uniforms for the camera's `view`: the environment, and per
/// object its eye-to-object matrix, material, shape and lights.
pub fn gpu_bytes(scene: &Scene, view: &DMat4) -> Vec<u8> {
    let env = scene.environment;
    let mut bytes = Vec::with_capacity(GPU_BYTES);
    let count = scene.objects.len().min(MAX_TRACED);
    bytes.extend_from_slice(bytemuck::cast_slice(&[
        env.x as f32,
        env.y as f32,
        env.z as f32,
        count as f32,
    ]));
    let (w, h) = scene
        .environment_image
        .as_ref()
        .map_or((0, 0), |i| (i.width, i.height));
    bytes.extend_from_slice(bytemuck::cast_slice(&[w, h, u32::from(w > 0), 0]));
    // Objects drawn into different viewports are different pictures (the
    // gallery's cells): a ray sees only those of its own.
    let mut viewports: Vec<Option<[u32; 4]>> = Vec::new();
    for o in scene.objects.iter().take(MAX_TRACED) {
        let group = viewports
            .iter()
            .position(|v| *v == o.viewport)
            .unwrap_or_else(|| {
                viewports.push(o.viewport);
                viewports.len() - 1
            });
        let m = &o.material;
        let v = |c: glam::DVec3, w: f32| [c.x as f32, c.y as f32, c.z as f32, w];
        let plane = matches!(o.mesh, MeshSource::Plane { .. });
        let lights = o.light_range(scene.lights.len());
        let traced = GpuTraced {
            eye_to_object: (*view * o.transform)
                .inverse()
                .to_cols_array()
                .map(|x| x as f32),
            ambient: v(m.ambient, m.shininess as f32),
            diffuse: v(m.diffuse, if plane { 1.0 } else { 0.0 }),
            specular: v(
                m.specular,
                if o.model == SpecularModel::Phong {
                    1.0
                } else {
                    0.0
                },
            ),
            emission: v(m.emission, if o.receive_shadows { 1.0 } else { 0.0 }),
            lights: [lights.start as u32, lights.len() as u32, group as u32, 0],
        };
        bytes.extend_from_slice(bytemuck::bytes_of(&traced));
    }
    bytes.resize(GPU_BYTES, 0);
    bytes
}
