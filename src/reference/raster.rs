//! The CPU reference rasteriser, in f64: the GPU's pipeline step by step on
//! the same triangles and matrices. Vertices go to clip space; triangles are
//! clipped to the near and far planes (and to the object's viewport) (0 <= z <= w, Vulkan's depth range),
//! culled by the sign of their framebuffer area like the GPU's
//! counter-clockwise front face, and sampled at pixel centres with a top-left
//! fill rule; attributes are interpolated perspective-correctly (or linearly
//! in screen space), depth-tested with LESS, and lit by the same formula.
//!
//! Texture maps and vertex colours are applied as their definitions say,
//! not as the shaders factor them: a Phong fragment is lit with the
//! material whose ambient and diffuse are the vertex colour (where it
//! replaces them) times the texel; a per-vertex draw is lit at its
//! vertices twice, once with only the ambient and diffuse (the primary
//! colour) and once with only the emission and specular (the secondary),
//! each clamped, and the fragment adds texel x primary to the secondary.

use glam::{DVec2, DVec3, DVec4};

use super::lighting::{safe_normalize, shade_lit, shade_parts, Direct, LightModel};
use super::Reference;
use crate::material::Material;
use crate::mesh::Mesh;
use crate::scene::{Interpolation, Scene, Shading};

/// What the fragment stage interpolates: 0 the colour (flat, Gouraud) or
/// the eye-space position (Phong), 1 the normal (Phong); for a per-vertex
/// draw that shadows fall on, 0 the colour without the shadow-casting
/// lights' direct terms, 2 the eye-space position, 4..8 those direct terms
/// (`glsl/interface.glsl` SHADOWED; an exact ray needs no normal); for a
/// per-vertex draw that reflects or refracts, 2 the eye-space position and
/// 3 the normal, where its rays start. Textures and vertex colours: `UV`
/// the texture coordinate (x, y), `COLOR` a Phong draw's vertex colour; a
/// textured per-vertex draw's secondary colour at `REST`, and its shadowed
/// lights' secondary terms from `REST + 1`.
const ATTRS: usize = 15;
const UV: usize = 8;
const COLOR: usize = 9;
const REST: usize = 10;

/// A vertex in clip space with what the fragment stage interpolates.
#[derive(Debug, Clone, Copy)]
struct ClipVertex {
    clip: DVec4,
    attrs: [DVec3; ATTRS],
}

impl ClipVertex {
    fn lerp(&self, other: &ClipVertex, t: f64) -> ClipVertex {
        ClipVertex {
            clip: self.clip + (other.clip - self.clip) * t,
            attrs: std::array::from_fn(|k| self.attrs[k] + (other.attrs[k] - self.attrs[k]) * t),
        }
    }
}

/// Clips a polygon to the half-space `distance(v) >= 0` (Sutherland-Hodgman).
fn clip_polygon(poly: &[ClipVertex], distance: impl Fn(&DVec4) -> f64) -> Vec<ClipVertex> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for (i, a) in poly.iter().enumerate() {
        let b = &poly[(i + 1) % poly.len()];
        let (da, db) = (distance(&a.clip), distance(&b.clip));
        if da >= 0.0 {
            out.push(*a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a.lerp(b, da / (da - db)));
        }
    }
    out
}

struct Target<'a> {
    width: usize,
    color: &'a mut [DVec3],
    depth: &'a mut [f64],
    object: &'a mut [i32],
}

/// How one object's fragments are coloured.
struct Fragments<'a> {
    shading: Shading,
    interpolation: Interpolation,
    cull_back: bool,
    object: i32,
    /// x, y, width, height in pixels; also the scissor.
    viewport: [f64; 4],
    /// Phong shading lights each fragment, with the ambient, diffuse,
    /// specular and emission colours given.
    light: &'a dyn Fn(DVec3, DVec3, [DVec3; 4]) -> DVec3,
    /// A Phong fragment's ambient, diffuse and specular: the material's,
    /// or (with vertex colours) `None`, the interpolated colour's and the
    /// material's specular.
    material: Option<[DVec3; 3]>,
    specular: DVec3,
    /// The texture maps it is drawn with (diffuse, specular, emission),
    /// and their samplers.
    maps: [Option<(&'a crate::texture::Mips, crate::texture::Sampler)>; 3],
    /// Its material's emission, which the emission map modulates.
    emission: DVec3,
    /// A per-vertex draw that shadows fall on: the direct terms set apart
    /// (attributes 4..8), each scaled by its light's visibility at the
    /// fragment's eye-space point and normal.
    shadowed: Option<ShadowedTerms<'a>>,
    /// A draw that reflects or refracts: its colour from the eye-space
    /// point, unit normal and lit colour (`super::traced`).
    optics: Option<&'a dyn Fn(DVec3, DVec3, DVec3) -> DVec3>,
}

/// The direct terms set apart, scaled by their lights' visibility at an
/// eye-space point.
type ShadowedTerms<'a> = &'a dyn Fn(DVec3, &[DVec3; 4]) -> DVec3;

/// The top-left rule for an edge from `a` to `b` of a triangle with positive
/// area in (x right, y down) coordinates: a sample exactly on the edge belongs
/// to the triangle if the edge is a top edge or a left edge.
fn owns_edge(a: [f64; 2], b: [f64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    (dy == 0.0 && dx > 0.0) || dy < 0.0
}

fn rasterise(target: &mut Target, v: [&ClipVertex; 3], provoking: &ClipVertex, f: &Fragments) {
    let [vx, vy, vw, vh] = f.viewport;
    let screen = v.map(|p| {
        let inv_w = 1.0 / p.clip.w;
        [
            vx + (p.clip.x * inv_w + 1.0) * 0.5 * vw,
            vy + (p.clip.y * inv_w + 1.0) * 0.5 * vh,
            p.clip.z * inv_w,
            inv_w,
        ]
    });
    let edge = |a: &[f64; 4], b: &[f64; 4], x: f64, y: f64| {
        (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
    };
    let area = edge(&screen[0], &screen[1], screen[2][0], screen[2][1]);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    // Front faces are counter-clockwise as Vulkan defines it, which in these
    // (y down) coordinates is a negative area.
    let front = area < 0.0;
    if f.cull_back && !front {
        return;
    }
    // Work with positive orientation: swap two vertices of negative triangles.
    let order = if area > 0.0 { [0, 1, 2] } else { [0, 2, 1] };
    let s = order.map(|i| screen[i]);
    let vv = order.map(|i| v[i]);
    let area = area.abs();
    // The bounding box, clipped to the viewport (the scissor).
    let span = |k: usize, lo: f64, len: f64| {
        let min = s.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let max = s.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
        (
            min.floor().max(lo) as usize,
            max.ceil().min(lo + len) as usize,
        )
    };
    let (min_x, max_x) = span(0, vx, vw);
    let (min_y, max_y) = span(1, vy, vh);
    let owns = [
        owns_edge([s[1][0], s[1][1]], [s[2][0], s[2][1]]),
        owns_edge([s[2][0], s[2][1]], [s[0][0], s[0][1]]),
        owns_edge([s[0][0], s[0][1]], [s[1][0], s[1][1]]),
    ];
    for y in min_y..max_y {
        let py = y as f64 + 0.5;
        for x in min_x..max_x {
            let px = x as f64 + 0.5;
            let e = [
                edge(&s[1], &s[2], px, py),
                edge(&s[2], &s[0], px, py),
                edge(&s[0], &s[1], px, py),
            ];
            // With positive area the inside has e > 0 (this edge function's sign
            // convention), edges go to their owners.
            let inside = (0..3).all(|k| e[k] > 0.0 || (e[k] == 0.0 && owns[k]));
            if !inside {
                continue;
            }
            let l = e.map(|ek| ek / area);
            let z = l[0] * s[0][2] + l[1] * s[1][2] + l[2] * s[2][2];
            let i = y * target.width + x;
            if !(0.0..=1.0).contains(&z) || z >= target.depth[i] {
                continue;
            }
            let b = match f.interpolation {
                Interpolation::Screen => l,
                Interpolation::Perspective => {
                    let q = [l[0] * s[0][3], l[1] * s[1][3], l[2] * s[2][3]];
                    let sum = q[0] + q[1] + q[2];
                    q.map(|qk| qk / sum)
                }
            };
            let with = |b: [f64; 3], k: usize| {
                vv[0].attrs[k] * b[0] + vv[1].attrs[k] * b[1] + vv[2].attrs[k] * b[2]
            };
            let attr = |k: usize| with(b, k);
            let [td, ts, te] = f
                .maps
                .map(|m| m.map_or(DVec3::ONE, |t| texel_at(t, f, &s, &vv, area, [px, py])));
            let textured = f.maps.iter().any(Option::is_some);
            // A per-vertex draw with maps: primary x diffuse texel, secondary x
            // specular texel, and the emission x its texel.
            let combine = |primary: DVec3, secondary: DVec3| {
                (primary * td + secondary * ts + f.emission * te).clamp(DVec3::ZERO, DVec3::ONE)
            };
            let mut color = match f.shading {
                Shading::Flat if textured => combine(provoking.attrs[0], provoking.attrs[REST]),
                Shading::Flat => provoking.attrs[0],
                Shading::Gouraud if textured && f.shadowed.is_none() => {
                    combine(attr(0), attr(REST))
                }
                Shading::Gouraud => attr(0),
                Shading::Phong => {
                    let [a, d, sp] = f.material.unwrap_or_else(|| {
                        let c = attr(COLOR);
                        [c, c, f.specular]
                    });
                    let terms = [a * td, d * td, sp * ts, f.emission * te];
                    (f.light)(attr(0), safe_normalize(attr(1)), terms)
                }
            };
            if let Some(shadowed) = f.shadowed {
                // The lookup point is perspective-correct, as the GPU's is.
                let q = [l[0] * s[0][3], l[1] * s[1][3], l[2] * s[2][3]];
                let sum = q[0] + q[1] + q[2];
                let eye = with(q.map(|qk| qk / sum), 2);
                let flat = f.shading == Shading::Flat;
                let at = |k: usize| if flat { provoking.attrs[k] } else { attr(k) };
                let parts = std::array::from_fn(|k| at(4 + k));
                if textured {
                    let rest_parts = std::array::from_fn(|k| at(REST + 1 + k));
                    let primary = at(0) + shadowed(eye, &parts);
                    let secondary = at(REST) + shadowed(eye, &rest_parts);
                    color = combine(primary, secondary);
                } else {
                    color = (at(0) + shadowed(eye, &parts)).clamp(DVec3::ZERO, DVec3::ONE);
                }
            }
            if let Some(optics) = f.optics {
                // Per-vertex draws start their rays at the perspective-correct
                // point and normal, as the GPU's SHADOWED variants do.
                let (eye, normal) = if f.shading == Shading::Phong {
                    (attr(0), safe_normalize(attr(1)))
                } else {
                    let q = [l[0] * s[0][3], l[1] * s[1][3], l[2] * s[2][3]];
                    let sum = q[0] + q[1] + q[2];
                    let b = q.map(|qk| qk / sum);
                    (with(b, 2), safe_normalize(with(b, 3)))
                };
                color = optics(eye, normal, color);
            }
            target.depth[i] = z;
            target.color[i] = color;
            target.object[i] = f.object;
        }
    }
}

/// What the vertex stage of one object needs.
struct VertexStage<'a> {
    model: &'a LightModel,
    object: &'a crate::scene::Object,
    transforms: &'a crate::scene::camera::Transforms,
    /// Whether a light reaches an eye-space point (its shadow rays).
    lit: &'a dyn Fn(DVec3, &crate::light::EyeLight) -> bool,
    /// Per-vertex with shadows falling on it: shadow-casting lights' terms apart.
    split: bool,
    textured: bool,
    colored: bool,
}

impl VertexStage<'_> {
    /// Vertex `v` of `mesh` in clip space, with what its fragments
    /// interpolate (`ATTRS`).
    fn vertex(&self, mesh: &Mesh, v: usize) -> ClipVertex {
        let (o, model, t) = (self.object, self.model, self.transforms);
        let (p, n) = (mesh.positions[v], mesh.normals[v]);
        let eye = t.model_view.transform_point3(p);
        let normal = safe_normalize(t.normal * n);
        let mut attrs = [DVec3::ZERO; ATTRS];
        // The vertex's material: its colour, where it replaces the ambient
        // and diffuse.
        let mut m = o.material;
        if self.colored {
            (m.ambient, m.diffuse) = (mesh.colors[v], mesh.colors[v]);
            attrs[COLOR] = mesh.colors[v];
        }
        if let Some(uv) = mesh.uvs.get(v) {
            attrs[UV] = DVec3::new(uv.x, uv.y, 0.0);
        }
        // A per-vertex draw with maps: its primary colour (ambient and
        // diffuse only) and secondary (specular only); the fragment adds
        // the emission.
        let primary = Material {
            specular: DVec3::ZERO,
            emission: DVec3::ZERO,
            ..m
        };
        let secondary = Material {
            ambient: DVec3::ZERO,
            diffuse: DVec3::ZERO,
            emission: DVec3::ZERO,
            ..m
        };
        let apart = |l: &crate::light::EyeLight| {
            if l.shadow {
                Direct::Apart
            } else {
                Direct::Keep
            }
        };
        let lit_with =
            |m: &Material| shade_lit(model, m, o.model, eye, normal, &|l| (self.lit)(eye, l));
        if o.shading == Shading::Phong {
            attrs[0] = eye;
            attrs[1] = normal;
        } else if self.split && self.textured {
            let (base, parts) = shade_parts(model, &primary, o.model, eye, normal, &apart);
            let (rest, rest_parts) = shade_parts(model, &secondary, o.model, eye, normal, &apart);
            attrs[0] = base;
            attrs[4..8].copy_from_slice(&parts);
            attrs[REST] = rest;
            attrs[REST + 1..].copy_from_slice(&rest_parts);
        } else if self.split {
            let (base, parts) = shade_parts(model, &m, o.model, eye, normal, &apart);
            attrs[0] = base;
            attrs[4..8].copy_from_slice(&parts);
        } else if self.textured {
            attrs[0] = lit_with(&primary);
            attrs[REST] = lit_with(&secondary);
        } else {
            attrs[0] = lit_with(&m);
        }
        if o.shading != Shading::Phong {
            attrs[2] = eye;
            attrs[3] = normal;
        }
        ClipVertex {
            clip: t.mvp * p.extend(1.0),
            attrs,
        }
    }
}

/// The texel at pixel centre `p` of the triangle of screen vertices `s`
/// (with positive `area`) and clip vertices `v`. The level of detail comes
/// from the coordinate's differences across the pixel's 2 x 2 quad, from
/// its top-left pixel right and down (Vulkan's coarse derivatives, the
/// triangle's planes extended past it as a quad's helper pixels are).
fn texel_at(
    (mips, sampler): (&crate::texture::Mips, crate::texture::Sampler),
    f: &Fragments,
    s: &[[f64; 4]; 3],
    v: &[&ClipVertex; 3],
    area: f64,
    [px, py]: [f64; 2],
) -> DVec3 {
    let edge = |a: &[f64; 4], b: &[f64; 4], x: f64, y: f64| {
        (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
    };
    let uv_at = |x: f64, y: f64| {
        let e = [
            edge(&s[1], &s[2], x, y),
            edge(&s[2], &s[0], x, y),
            edge(&s[0], &s[1], x, y),
        ];
        let l = e.map(|ek| ek / area);
        // Flat shading interpolates the coordinate perspective-correctly
        // whatever `interpolation` says (it interpolates nothing else).
        let b = match (f.interpolation, f.shading) {
            (Interpolation::Screen, Shading::Gouraud | Shading::Phong) => l,
            _ => {
                let q = [l[0] * s[0][3], l[1] * s[1][3], l[2] * s[2][3]];
                let sum = q[0] + q[1] + q[2];
                q.map(|qk| qk / sum)
            }
        };
        let uv = v[0].attrs[UV] * b[0] + v[1].attrs[UV] * b[1] + v[2].attrs[UV] * b[2];
        DVec2::new(uv.x, uv.y)
    };
    let uv = uv_at(px, py);
    // The quad's top-left pixel centre.
    let (qx, qy) = (px - (px - 0.5) % 2.0, py - (py - 0.5) % 2.0);
    let q = uv_at(qx, qy);
    let dx = uv_at(qx + 1.0, qy) - q;
    let dy = uv_at(qx, qy + 1.0) - q;
    mips.sample(&sampler, uv, dx, dy)
}

/// Renders `scene` on the CPU; `meshes` are its objects' meshes (`mesh::build_all`).
pub fn render(scene: &Scene, meshes: &[Mesh]) -> Reference {
    let (width, height) = (scene.output.width as usize, scene.output.height as usize);
    let mut color = scene
        .backdrop()
        .unwrap_or_else(|| vec![scene.output.background; width * height]);
    let mut depth = vec![1.0; width * height];
    let mut object = vec![-1; width * height];
    let mut target = Target {
        width,
        color: &mut color,
        depth: &mut depth,
        object: &mut object,
    };
    let all = LightModel::of(scene);
    // Shadow rays meet the casters' triangles exactly.
    let occluders = all
        .lights
        .iter()
        .any(|l| l.shadow)
        .then(|| super::occluders::Occluders::of(scene, meshes));
    let traced = scene
        .objects
        .iter()
        .any(crate::scene::Object::optical)
        .then(|| super::traced::Traced::new(scene, meshes, occluders.as_ref()));
    for (index, (o, mesh)) in scene.objects.iter().zip(meshes).enumerate() {
        let t = scene.transforms(o);
        let model = LightModel {
            lights: all.lights[o.light_range(all.lights.len())].to_vec(),
            ..all.clone()
        };
        let lit = |p: DVec3, l: &crate::light::EyeLight| {
            !o.receive_shadows
                || !occluders
                    .as_ref()
                    .is_some_and(|occ| occ.block(p, l, 1e-9 * (1.0 + p.length())))
        };
        // Lit with the ambient, diffuse, specular and emission colours given.
        let light = |p: DVec3, n: DVec3, [ambient, diffuse, specular, emission]: [DVec3; 4]| {
            let m = Material {
                ambient,
                diffuse,
                specular,
                emission,
                ..o.material
            };
            shade_lit(&model, &m, o.model, p, n, &|l| lit(p, l))
        };
        let maps = [&o.texture, &o.specular_texture, &o.emission_texture];
        let textured = !mesh.uvs.is_empty() && maps.iter().any(|t| t.is_some());
        let colored = o.vertex_colors && !mesh.colors.is_empty();
        // Lit per vertex with shadows falling on it: the shadow-casting
        // lights' direct terms (four at most) apart, for the fragments.
        let split = occluders.is_some() && o.receive_shadows && o.shading != Shading::Phong;
        let casting: Vec<&crate::light::EyeLight> =
            model.lights.iter().filter(|l| l.shadow).take(4).collect();
        let shadowed = |p: DVec3, parts: &[DVec3; 4]| {
            casting
                .iter()
                .zip(parts)
                .filter(|(l, _)| lit(p, l))
                .map(|(_, part)| *part)
                .sum::<DVec3>()
        };
        let optics = |p: DVec3, n: DVec3, lit: DVec3| match &traced {
            Some(t) => t.color(index, p, n, lit),
            None => lit,
        };
        let stage = VertexStage {
            model: &model,
            object: o,
            transforms: &t,
            lit: &lit,
            split,
            textured,
            colored,
        };
        let vertices: Vec<ClipVertex> = (0..mesh.positions.len())
            .map(|v| stage.vertex(mesh, v))
            .collect();
        let srgb = scene.output.color_space == crate::scene::ColorSpace::Srgb;
        let mips = maps.map(|t| {
            let t = t.as_ref().filter(|_| textured)?;
            Some((crate::texture::Mips::build(t, srgb), t.sampler))
        });
        let fragments = Fragments {
            shading: o.shading,
            interpolation: o.interpolation,
            cull_back: crate::mesh::culls_back(o, mesh),
            object: index as i32,
            viewport: o
                .viewport_in(scene.output.width, scene.output.height)
                .map(f64::from),
            light: &light,
            material: (!colored).then_some([
                o.material.ambient,
                o.material.diffuse,
                o.material.specular,
            ]),
            specular: o.material.specular,
            maps: std::array::from_fn(|k| mips[k].as_ref().map(|(m, s)| (m, *s))),
            emission: o.material.emission,
            shadowed: split.then_some(&shadowed as ShadowedTerms),
            optics: traced
                .as_ref()
                .filter(|_| o.material.reflect > 0.0 || o.material.refract > 0.0)
                .map(|_| &optics as &dyn Fn(DVec3, DVec3, DVec3) -> DVec3),
        };
        for tri in mesh.triangles() {
            let poly = tri.map(|k| vertices[k]);
            // The provoking vertex is the triangle's first, before and after clipping.
            let provoking = poly[0];
            let near = clip_polygon(&poly, |c| c.z);
            let clipped = clip_polygon(&near, |c| c.w - c.z);
            for k in 1..clipped.len().saturating_sub(1) {
                rasterise(
                    &mut target,
                    [&clipped[0], &clipped[k], &clipped[k + 1]],
                    &provoking,
                    &fragments,
                );
            }
        }
    }
    Reference::from_linear(&scene.output, &color, object)
}
