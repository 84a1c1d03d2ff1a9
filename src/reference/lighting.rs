//! The lighting formula in f64, line for line the same as
//! `glsl/lighting.glsl` (guards included), for the CPU and analytic references.

use glam::DVec3;

use super::optics::reflect;
use crate::light::EyeLight;
use crate::material::Material;
use crate::scene::SpecularModel;

/// What a frame's lighting needs besides the surface: eye-space lights and the light model.
#[derive(Debug, Clone)]
pub struct LightModel {
    pub lights: Vec<EyeLight>,
    pub global_ambient: DVec3,
    pub local_viewer: bool,
}

impl LightModel {
    pub fn of(scene: &crate::Scene) -> Self {
        Self {
            lights: scene.eye_lights(),
            global_ambient: scene.lighting.global_ambient,
            local_viewer: scene.lighting.local_viewer,
        }
    }
}

/// `safe_normalize` of the shaders: zero stays zero.
pub fn safe_normalize(v: DVec3) -> DVec3 {
    let len2 = v.length_squared();
    if len2 > 1e-30 {
        v / len2.sqrt()
    } else {
        DVec3::ZERO
    }
}

/// `spec_pow` of the shaders: x^0 = 1, and 0 for x <= 0 otherwise.
pub fn spec_pow(x: f64, n: f64) -> f64 {
    if n == 0.0 {
        1.0
    } else if x > 0.0 {
        x.powf(n)
    } else {
        0.0
    }
}

/// The colour at eye-space point `p` with eye-space unit (or zero) normal `n`,
/// clamped to [0, 1].
pub fn shade(
    model: &LightModel,
    m: &Material,
    specular: SpecularModel,
    p: DVec3,
    n: DVec3,
) -> DVec3 {
    shade_lit(model, m, specular, p, n, &|_| true)
}

/// `shade`, with `lit(light)` saying whether nothing blocks the light from
/// `p`: where it says not, that light's diffuse and specular terms are
/// dropped (its ambient term stays), as the shadow pass does on the GPU.
pub fn shade_lit(
    model: &LightModel,
    m: &Material,
    specular: SpecularModel,
    p: DVec3,
    n: DVec3,
    lit: &dyn Fn(&EyeLight) -> bool,
) -> DVec3 {
    shade_lit_seen(model, m, specular, p, n, view_vector(model, p), lit)
}

/// `shade_lit` seen from the unit direction `v` (from `p` towards the
/// viewer): a reflected or refracted ray's hit is seen along the ray.
pub fn shade_lit_seen(
    model: &LightModel,
    m: &Material,
    specular: SpecularModel,
    p: DVec3,
    n: DVec3,
    v: DVec3,
    lit: &dyn Fn(&EyeLight) -> bool,
) -> DVec3 {
    let (color, _) = shade_parts_seen(model, m, specular, p, n, v, &|light| {
        if light.shadow && !lit(light) {
            Direct::Drop
        } else {
            Direct::Keep
        }
    });
    color.clamp(DVec3::ZERO, DVec3::ONE)
}

/// The direction to the viewer the formula uses at eye-space `p`.
fn view_vector(model: &LightModel, p: DVec3) -> DVec3 {
    if model.local_viewer {
        safe_normalize(-p)
    } else {
        DVec3::Z
    }
}

/// What becomes of a light's direct (diffuse and specular) terms.
pub enum Direct {
    Keep,
    Drop,
    /// Set apart, for per-fragment shadows of per-vertex lighting.
    Apart,
}

/// The formula's sum, unclamped, with each light's direct terms kept,
/// dropped or set apart as `direct` says; the lights set apart (at most
/// four, as `glsl/lighting.glsl` `light_sum` has it) in order.
pub fn shade_parts(
    model: &LightModel,
    m: &Material,
    specular: SpecularModel,
    p: DVec3,
    n: DVec3,
    direct: &dyn Fn(&EyeLight) -> Direct,
) -> (DVec3, [DVec3; 4]) {
    shade_parts_seen(model, m, specular, p, n, view_vector(model, p), direct)
}

/// `shade_parts` seen from the unit direction `v`.
fn shade_parts_seen(
    model: &LightModel,
    m: &Material,
    specular: SpecularModel,
    p: DVec3,
    n: DVec3,
    v: DVec3,
    direct: &dyn Fn(&EyeLight) -> Direct,
) -> (DVec3, [DVec3; 4]) {
    let mut parts = [DVec3::ZERO; 4];
    let mut slot = 0;
    let mut color = m.emission + model.global_ambient * m.ambient;
    for light in &model.lights {
        let mut att = 1.0;
        let mut spot = 1.0;
        let l = if light.directional {
            light.position
        } else {
            let to_light = light.position - p;
            let d = to_light.length();
            let l = safe_normalize(to_light);
            let a = light.attenuation;
            let denominator = a.x + a.y * d + a.z * d * d;
            att = if denominator > 1.0 {
                1.0 / denominator
            } else {
                1.0
            };
            if let Some(cos_cutoff) = light.spot_cos_cutoff {
                let c = (-l).dot(light.spot_direction);
                spot = if c >= cos_cutoff {
                    spec_pow(c.max(0.0), light.spot_exponent)
                } else {
                    0.0
                };
            }
            l
        };
        let n_dot_l = n.dot(l);
        let mut term = light.ambient * m.ambient;
        let what = direct(light);
        let apart = matches!(what, Direct::Apart) && slot < 4;
        if n_dot_l > 0.0 && !matches!(what, Direct::Drop) {
            let s = match specular {
                SpecularModel::Phong => reflect(-l, n).dot(v),
                SpecularModel::BlinnPhong => n.dot(safe_normalize(l + v)),
            };
            let diffuse = n_dot_l * light.diffuse * m.diffuse;
            let specular = spec_pow(s, m.shininess) * light.specular * m.specular;
            if apart {
                parts[slot] = (att * spot) * (diffuse + specular);
            } else {
                term += diffuse;
                term += specular;
            }
        }
        slot += usize::from(apart);
        color += (att * spot) * term;
    }
    (color, parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{Light, LightKind};
    use glam::DMat4;

    fn model(lights: &[Light], global_ambient: DVec3) -> LightModel {
        LightModel {
            lights: lights.iter().map(|l| l.to_eye(&DMat4::IDENTITY)).collect(),
            global_ambient,
            local_viewer: true,
        }
    }

    fn light(kind: LightKind) -> Light {
        Light {
            kind,
            ambient: DVec3::ZERO,
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
            attenuation: DVec3::X,
            shadow: false,
        }
    }

    fn matte(diffuse: f64) -> Material {
        Material {
            ambient: DVec3::ZERO,
            diffuse: DVec3::splat(diffuse),
            specular: DVec3::ZERO,
            emission: DVec3::ZERO,
            shininess: 0.0,
            ..Material::default()
        }
    }

    // The surface point is (0, 0, -5) in eye space, facing the eye: N = (0, 0, 1).
    const P: DVec3 = DVec3::new(0.0, 0.0, -5.0);

    #[test]
    fn directional_light_by_hand() {
        let l = light(LightKind::Directional {
            to_light: DVec3::new(0.0, 0.6, 0.8),
        });
        let mut m = matte(0.5);
        m.specular = DVec3::splat(0.5);
        m.shininess = 10.0;
        let c = shade(
            &model(&[l], DVec3::ZERO),
            &m,
            SpecularModel::BlinnPhong,
            P,
            DVec3::Z,
        );
        // 0.8 * 0.5 diffuse + ((N.H)^2 = 0.9)^5 * 0.5 specular.
        assert!((c.x - (0.4 + 0.5 * 0.59049)).abs() < 1e-12, "{c}");
        let c = shade(
            &model(&[l], DVec3::ZERO),
            &m,
            SpecularModel::Phong,
            P,
            DVec3::Z,
        );
        // R.V = 0.8 at the centre.
        assert!((c.x - (0.4 + 0.5 * 0.8f64.powi(10))).abs() < 1e-12, "{c}");
    }

    #[test]
    fn point_light_by_hand() {
        let mut l = light(LightKind::Point {
            position: DVec3::new(3.0, 0.0, -1.0),
        });
        l.attenuation = DVec3::new(1.0, 0.5, 0.25);
        l.specular = DVec3::ZERO;
        let c = shade(
            &model(&[l], DVec3::ZERO),
            &matte(1.0),
            SpecularModel::BlinnPhong,
            P,
            DVec3::Z,
        );
        // to_light = (3, 0, 4): d = 5, N.L = 0.8, att = 1 / (1 + 2.5 + 6.25).
        assert!((c.x - 0.8 / 9.75).abs() < 1e-12, "{c}");
    }

    #[test]
    fn spot_light_by_hand() {
        let mut l = light(LightKind::Spot {
            position: DVec3::new(0.0, 0.0, -1.0),
            direction: DVec3::new(0.0, 0.6, -0.8),
            cutoff: 45.0,
            exponent: 3.0,
        });
        l.specular = DVec3::ZERO;
        let c = shade(
            &model(&[l], DVec3::ZERO),
            &matte(1.0),
            SpecularModel::BlinnPhong,
            P,
            DVec3::Z,
        );
        // v = (0, 0, -1) from the light to the point; v.d = 0.8 (36.9 degrees < 45):
        // spot = 0.8^3; N.L = 1; att = 1.
        assert!((c.x - 0.512).abs() < 1e-12, "{c}");
        if let LightKind::Spot { ref mut cutoff, .. } = l.kind {
            *cutoff = 30.0;
        }
        let c = shade(
            &model(&[l], DVec3::ZERO),
            &matte(1.0),
            SpecularModel::BlinnPhong,
            P,
            DVec3::Z,
        );
        assert_eq!(c, DVec3::ZERO, "outside a 30 degree cone");
    }

    #[test]
    fn ambient_terms_and_emission_by_hand() {
        let mut l = light(LightKind::Directional {
            to_light: -DVec3::Z,
        });
        l.ambient = DVec3::new(0.2, 0.4, 0.0);
        let m = Material {
            ambient: DVec3::new(0.5, 0.5, 0.5),
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
            emission: DVec3::new(0.1, 0.0, 0.0),
            shininess: 0.0,
            ..Material::default()
        };
        let c = shade(
            &model(&[l], DVec3::splat(0.2)),
            &m,
            SpecularModel::BlinnPhong,
            P,
            DVec3::Z,
        );
        // Behind the surface: 0.1 + 0.2 * 0.5 + (0.2, 0.4, 0) * 0.5.
        assert!((c - DVec3::new(0.3, 0.3, 0.1)).length() < 1e-12, "{c}");
    }

    #[test]
    fn guards_give_finite_documented_values() {
        let m = Material {
            ambient: DVec3::splat(0.5),
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
            emission: DVec3::ZERO,
            shininess: 0.0,
            ..Material::default()
        };
        let mut at_point = light(LightKind::Point { position: P });
        at_point.ambient = DVec3::splat(0.2);
        at_point.attenuation = DVec3::new(0.0, 1.0, 0.0);
        // A light at the surface point: L = 0, att = 1 (zero denominator): ambient only.
        let c = shade(
            &model(&[at_point], DVec3::ZERO),
            &m,
            SpecularModel::Phong,
            P,
            DVec3::Z,
        );
        assert_eq!(c, DVec3::splat(0.1));
        // A zero normal: ambient only.
        let sun = light(LightKind::Directional { to_light: DVec3::Z });
        let c = shade(
            &model(&[sun], DVec3::ZERO),
            &m,
            SpecularModel::BlinnPhong,
            P,
            DVec3::ZERO,
        );
        assert_eq!(c, DVec3::ZERO);
        // L = -V with N.L > 0 (infinite viewer, surface facing away): H = 0.
        let behind = light(LightKind::Directional {
            to_light: -DVec3::Z,
        });
        let mut far = model(&[behind], DVec3::ZERO);
        far.local_viewer = false;
        let mut shiny = m;
        shiny.shininess = 5.0;
        let c = shade(&far, &shiny, SpecularModel::BlinnPhong, P, -DVec3::Z);
        assert_eq!(c, DVec3::ONE, "diffuse 1 and no highlight");
        assert!(c.is_finite());
    }
}
