//! Light sources (lecture: "Light Sources", "Spotlight Effect") and their GPU
//! layout. Lights are given in world space and moved to eye space once per
//! frame, where the lighting is computed.

use glam::{DMat4, DVec3};

/// What kind of source, with its geometry in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// At infinity: a unit vector towards the light, the same for every vertex.
    Directional { to_light: DVec3 },
    /// At a position, shining every way.
    Point { position: DVec3 },
    /// At a position, shining into a cone about the unit `direction`.
    /// `cutoff` is the half-angle in degrees; 180 means "not a spot".
    Spot {
        position: DVec3,
        direction: DVec3,
        cutoff: f64,
        exponent: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    /// kc, kl, kq: `att = min(1 / (kc + kl d + kq d^2), 1)`; never all zero.
    pub attenuation: DVec3,
    /// Shadow-casting objects between a point and the light block its
    /// diffuse and specular terms there.
    pub shadow: bool,
}

/// A light in eye space, ready for the lighting formula (CPU or GPU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyeLight {
    /// Directional: the unit vector towards the light, w = 0. Else the position, w = 1.
    pub position: DVec3,
    pub directional: bool,
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    /// Unit cone axis (spot lights only).
    pub spot_direction: DVec3,
    /// cos(cutoff), or `None` when the light is not a spot.
    pub spot_cos_cutoff: Option<f64>,
    pub spot_exponent: f64,
    pub attenuation: DVec3,
    /// Casts shadows (`Light::shadow`).
    pub shadow: bool,
}

impl Light {
    /// The light in the eye space of `view`.
    pub fn to_eye(&self, view: &DMat4) -> EyeLight {
        let mut eye = EyeLight {
            position: DVec3::ZERO,
            directional: false,
            ambient: self.ambient,
            diffuse: self.diffuse,
            specular: self.specular,
            spot_direction: DVec3::ZERO,
            spot_cos_cutoff: None,
            spot_exponent: 0.0,
            attenuation: self.attenuation,
            shadow: self.shadow,
        };
        match self.kind {
            LightKind::Directional { to_light } => {
                eye.directional = true;
                eye.position = view.transform_vector3(to_light).normalize();
            }
            LightKind::Point { position } => eye.position = view.transform_point3(position),
            LightKind::Spot {
                position,
                direction,
                cutoff,
                exponent,
            } => {
                eye.position = view.transform_point3(position);
                eye.spot_direction = view.transform_vector3(direction).normalize();
                eye.spot_cos_cutoff = (cutoff < 180.0).then(|| cutoff.to_radians().cos());
                eye.spot_exponent = exponent;
            }
        }
        eye
    }
}

/// Most lights one frame can hold (`MAX_LIGHTS` in `glsl/lighting.glsl`).
pub const MAX_LIGHTS: usize = 16;

/// `Light` in `glsl/lighting.glsl`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    pub position: [f32; 4],
    pub ambient: [f32; 4],
    pub diffuse: [f32; 4],
    pub specular: [f32; 4],
    pub spot: [f32; 4],
    pub attenuation: [f32; 4],
}

/// `Frame` in `glsl/lighting.glsl`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuFrame {
    pub global_ambient: [f32; 4],
    pub lights: [GpuLight; MAX_LIGHTS],
}

fn v4(v: DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

impl From<&EyeLight> for GpuLight {
    fn from(l: &EyeLight) -> Self {
        Self {
            position: v4(l.position, if l.directional { 0.0 } else { 1.0 }),
            ambient: v4(l.ambient, 0.0),
            diffuse: v4(l.diffuse, 0.0),
            specular: v4(l.specular, 0.0),
            spot: v4(l.spot_direction, l.spot_cos_cutoff.unwrap_or(-2.0)),
            attenuation: v4(l.attenuation, l.spot_exponent),
        }
    }
}

impl GpuFrame {
    pub fn new(global_ambient: DVec3, lights: &[EyeLight]) -> Self {
        assert!(
            lights.len() <= MAX_LIGHTS,
            "scene validation caps the light count"
        );
        let mut frame = Self {
            global_ambient: v4(global_ambient, 0.0),
            lights: [GpuLight::default(); MAX_LIGHTS],
        };
        for (slot, light) in frame.lights.iter_mut().zip(lights) {
            *slot = light.into();
        }
        frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gpu_layouts_match_std140() {
        assert_eq!(std::mem::size_of::<GpuLight>(), 96);
        assert_eq!(std::mem::size_of::<GpuFrame>(), 16 + 96 * MAX_LIGHTS);
        assert_eq!(std::mem::offset_of!(GpuFrame, lights), 16);
    }

    #[test]
    fn lights_move_to_eye_space() {
        let view = DMat4::look_at_rh(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y);
        let spot = Light {
            kind: LightKind::Spot {
                position: DVec3::new(0.0, 3.0, 0.0),
                direction: DVec3::new(0.0, -2.0, 0.0),
                cutoff: 60.0,
                exponent: 2.0,
            },
            ambient: DVec3::ZERO,
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
            attenuation: DVec3::X,
            shadow: false,
        };
        let eye = spot.to_eye(&view);
        assert!((eye.position - DVec3::new(0.0, 3.0, -5.0)).length() < 1e-12);
        assert!((eye.spot_direction - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12);
        assert!((eye.spot_cos_cutoff.unwrap() - 0.5).abs() < 1e-12);
        let gpu = GpuLight::from(&eye);
        assert_eq!(gpu.position[3], 1.0);
        assert_eq!(gpu.attenuation[3], 2.0);
    }
}
