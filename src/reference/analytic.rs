//! The analytic reference: for built-in spheres and planes, each pixel's ray
//! meets the exact surface, whose exact normal is lit per pixel by the same
//! formula. It answers "how far is this shading method, on this mesh, from
//! the ideal surface?", whatever the scene's shading mode or tessellation.
//! Shadows are exact too: a point is in a light's shadow when the segment to
//! the light (the ray towards it, for a directional light) meets an exact
//! sphere or plane that casts shadows. So are reflection and refraction:
//! one bounce against the exact shapes (`super::optics`).

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::lighting::{safe_normalize, shade_lit, shade_lit_seen, LightModel};
use super::optics;
use super::Reference;
use crate::error::{Error, Result};
use crate::light::EyeLight;
use crate::scene::{camera, Cull, MeshSource, Scene};

enum Surface {
    /// The unit sphere of the object's space.
    Sphere { cull_back: bool },
    /// The square -1..1 in the object's XZ plane.
    Plane,
}

struct Object {
    surface: Surface,
    cast_shadows: bool,
    receive_shadows: bool,
    viewport: [u32; 4],
    lights: LightModel,
    inverse: DMat4,
    normal: DMat3,
}

/// Renders `scene` exactly. Every object must be a built-in sphere or plane.
pub fn render(scene: &Scene) -> Result<Reference> {
    let all = LightModel::of(scene);
    let objects = scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let surface = match o.mesh {
                MeshSource::Sphere { .. } => Surface::Sphere {
                    cull_back: o.cull == Cull::Back,
                },
                MeshSource::Plane { .. } => Surface::Plane,
                ref other => {
                    return Err(Error::Usage(format!(
                    "{}: the analytic reference models spheres and planes only; object {} is {}",
                    scene.path.display(),
                    i + 1,
                    other.describe()
                )))
                }
            };
            let model_view = scene.camera.view() * o.transform;
            Ok(Object {
                surface,
                cast_shadows: o.cast_shadows,
                receive_shadows: o.receive_shadows,
                viewport: o.viewport_in(scene.output.width, scene.output.height),
                lights: LightModel {
                    lights: all.lights[o.light_range(all.lights.len())].to_vec(),
                    ..all.clone()
                },
                inverse: model_view.inverse(),
                normal: camera::normal_matrix(&model_view),
            })
        })
        .collect::<Result<Vec<_>>>()?;

    let (width, height) = (scene.output.width as usize, scene.output.height as usize);
    let unproject = scene.camera.projection().inverse();
    let background = scene.output.background.clamp(DVec3::ZERO, DVec3::ONE);
    let mut color = scene
        .backdrop()
        .unwrap_or_else(|| vec![background; width * height]);
    let mut ids = vec![-1; width * height];
    for y in 0..height {
        for x in 0..width {
            // The nearest hit: ray parameter, object, eye-space point and normal.
            let mut best: Option<(f64, usize, DVec3, DVec3)> = None;
            for (i, o) in objects.iter().enumerate() {
                let [vx, vy, vw, vh] = o.viewport.map(|v| v as usize);
                if x < vx || y < vy || x >= vx + vw || y >= vy + vh {
                    continue;
                }
                let ndc_x = ((x - vx) as f64 + 0.5) / vw as f64 * 2.0 - 1.0;
                let ndc_y = ((y - vy) as f64 + 0.5) / vh as f64 * 2.0 - 1.0;
                let at = |z: f64| {
                    let p: DVec4 = unproject * DVec4::new(ndc_x, ndc_y, z, 1.0);
                    p.truncate() / p.w
                };
                // The pixel's ray in eye space from the near plane (t = 0) to the far plane (t = 1).
                let (near, far) = (at(0.0), at(1.0));
                let dir = far - near;
                let origin = o.inverse.transform_point3(near);
                let d = o.inverse.transform_vector3(dir);
                if let Some((t, n_obj)) = intersect(&o.surface, origin, d, o, dir) {
                    if best.is_none_or(|(bt, ..)| t < bt) {
                        let p_eye = near + dir * t;
                        best = Some((t, i, p_eye, safe_normalize(o.normal * n_obj)));
                    }
                }
            }
            if let Some((_, i, p_eye, n_eye)) = best {
                let obj = &scene.objects[i];
                let lit = |light: &EyeLight| {
                    !objects[i].receive_shadows || !blocked(&objects, p_eye, light)
                };
                let lit = shade_lit(
                    &objects[i].lights,
                    &obj.material,
                    obj.model,
                    p_eye,
                    n_eye,
                    &lit,
                );
                let view = pixel_ray(&unproject, &objects[i], x, y);
                color[y * width + x] = traced(scene, &objects, i, p_eye, n_eye, view, lit);
                ids[y * width + x] = i as i32;
            }
        }
    }
    Ok(Reference::from_linear(&scene.output, &color, ids))
}

/// The unit direction of pixel (x, y)'s ray in eye space, through
/// object `o`'s viewport.
fn pixel_ray(unproject: &DMat4, o: &Object, x: usize, y: usize) -> DVec3 {
    let [vx, vy, vw, vh] = o.viewport.map(f64::from);
    let ndc_x = (x as f64 - vx + 0.5) / vw * 2.0 - 1.0;
    let ndc_y = (y as f64 - vy + 0.5) / vh * 2.0 - 1.0;
    let at = |z: f64| {
        let p: DVec4 = *unproject * DVec4::new(ndc_x, ndc_y, z, 1.0);
        p.truncate() / p.w
    };
    safe_normalize(at(1.0) - at(0.0))
}

/// Object `i`'s colour at eye-space `p` (unit normal `n`) seen along the
/// unit ray `view`, `lit` its lit colour there: with its material's shares
/// of what the reflected and refracted rays see.
fn traced(
    scene: &Scene,
    objects: &[Object],
    i: usize,
    p: DVec3,
    n: DVec3,
    view: DVec3,
    lit: DVec3,
) -> DVec3 {
    let m = &scene.objects[i].material;
    optics::combine(
        m,
        lit,
        || seen(scene, objects, p, optics::mirror(view, n), i),
        || match objects[i].surface {
            // A thin sheet: the ray leaves it as it came.
            Surface::Plane => seen(scene, objects, p, view, i),
            Surface::Sphere { .. } => {
                let exit = |origin: DVec3, dir: DVec3| sphere_exit(&objects[i], origin, dir);
                match optics::through_solid(p, n, view, m.ior, &exit) {
                    Some((q, out)) => seen(scene, objects, q, out, i),
                    None => DVec3::ZERO,
                }
            }
        },
    )
}

/// Where the ray from `origin` (on or in object `o`'s sphere) along `dir`
/// leaves the sphere, and the outward unit normal there (eye space).
fn sphere_exit(o: &Object, origin: DVec3, dir: DVec3) -> Option<(DVec3, DVec3)> {
    let (oo, d) = (
        o.inverse.transform_point3(origin),
        o.inverse.transform_vector3(dir),
    );
    let a = d.dot(d);
    let t0 = -oo.dot(d) / a;
    let closest = oo + t0 * d;
    let h2 = (1.0 - closest.dot(closest)).max(0.0);
    let t = t0 + (h2 / a).sqrt();
    let q = oo + t * d;
    Some((origin + t * dir, safe_normalize(o.normal * q)))
}

/// What a ray from eye-space `origin` along the unit `dir` sees: the
/// nearest object but `skip` of those drawn in `skip`'s viewport (another
/// viewport is another picture), lit there as seen along the ray (with its
/// shadows), or the environment.
fn seen(scene: &Scene, objects: &[Object], origin: DVec3, dir: DVec3, skip: usize) -> DVec3 {
    let t_min = 1e-9 * (1.0 + origin.length());
    let mut best: Option<(f64, usize, DVec3)> = None;
    for (i, o) in objects.iter().enumerate() {
        if i == skip || o.viewport != objects[skip].viewport {
            continue;
        }
        let (oo, d) = (
            o.inverse.transform_point3(origin),
            o.inverse.transform_vector3(dir),
        );
        if let Some((t, n_obj)) = ray_hit(&o.surface, oo, d, t_min) {
            if best.is_none_or(|(bt, ..)| t < bt) {
                best = Some((t, i, n_obj));
            }
        }
    }
    let Some((t, i, n_obj)) = best else {
        return scene.environment_seen(dir);
    };
    let p = origin + t * dir;
    let n = safe_normalize(objects[i].normal * n_obj);
    let obj = &scene.objects[i];
    let lit = |light: &EyeLight| !objects[i].receive_shadows || !blocked(objects, p, light);
    shade_lit_seen(
        &objects[i].lights,
        &obj.material,
        obj.model,
        p,
        n,
        -dir,
        &lit,
    )
}

/// The nearest hit of a ray (object space) at t > t_min, both sides of
/// every surface, and the object-space normal there.
fn ray_hit(surface: &Surface, origin: DVec3, d: DVec3, t_min: f64) -> Option<(f64, DVec3)> {
    match surface {
        Surface::Sphere { .. } => {
            let a = d.dot(d);
            let t0 = -origin.dot(d) / a;
            let closest = origin + t0 * d;
            let h2 = 1.0 - closest.dot(closest);
            if h2 < 0.0 {
                return None;
            }
            let h = (h2 / a).sqrt();
            [t0 - h, t0 + h]
                .into_iter()
                .find(|t| *t > t_min)
                .map(|t| (t, origin + t * d))
        }
        Surface::Plane => {
            if d.y == 0.0 {
                return None;
            }
            let t = -origin.y / d.y;
            let q = origin + d * t;
            (t > t_min && q.x.abs() <= 1.0 && q.z.abs() <= 1.0).then_some((t, DVec3::Y))
        }
    }
}

/// Whether a shadow-casting surface meets the segment from eye-space `p`
/// to the light (the ray towards it, for a directional light). Hits closer
/// to `p` than a millionth of its scale are the surface `p` lies on.
fn blocked(objects: &[Object], p: DVec3, light: &EyeLight) -> bool {
    let (d, t_max) = if light.directional {
        (light.position, f64::INFINITY)
    } else {
        (light.position - p, 1.0)
    };
    let t_min = 1e-9 * (1.0 + p.length()) / d.length().max(1e-300);
    objects.iter().filter(|o| o.cast_shadows).any(|o| {
        let origin = o.inverse.transform_point3(p);
        let d = o.inverse.transform_vector3(d);
        let inside = |t: f64| t > t_min && t < t_max;
        match o.surface {
            Surface::Sphere { .. } => {
                let (a, b, c) = (d.dot(d), 2.0 * origin.dot(d), origin.dot(origin) - 1.0);
                let disc = b * b - 4.0 * a * c;
                if disc < 0.0 {
                    return false;
                }
                let sq = disc.sqrt();
                inside((-b - sq) / (2.0 * a)) || inside((-b + sq) / (2.0 * a))
            }
            Surface::Plane => {
                if d.y == 0.0 {
                    return false;
                }
                let t = -origin.y / d.y;
                let q = origin + d * t;
                inside(t) && q.x.abs() <= 1.0 && q.z.abs() <= 1.0
            }
        }
    })
}

/// The nearest hit in 0 <= t <= 1 and the object-space normal there.
fn intersect(
    surface: &Surface,
    origin: DVec3,
    d: DVec3,
    o: &Object,
    eye_dir: DVec3,
) -> Option<(f64, DVec3)> {
    match surface {
        Surface::Sphere { cull_back } => {
            let (a, b, c) = (d.dot(d), 2.0 * origin.dot(d), origin.dot(origin) - 1.0);
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                return None;
            }
            let sq = disc.sqrt();
            for t in [(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)] {
                if !(0.0..=1.0).contains(&t) {
                    continue;
                }
                let n = origin + d * t;
                // A back-facing hit (the camera inside a culled sphere) is not drawn.
                let facing = (o.normal * n).dot(-eye_dir) > 0.0;
                if *cull_back && !facing {
                    continue;
                }
                return Some((t, n));
            }
            None
        }
        Surface::Plane => {
            if d.y == 0.0 {
                return None;
            }
            let t = -origin.y / d.y;
            let p = origin + d * t;
            ((0.0..=1.0).contains(&t) && p.x.abs() <= 1.0 && p.z.abs() <= 1.0)
                .then_some((t, DVec3::Y))
        }
    }
}
