//! How the viewer's mouse moves the camera: orbit about the target, pan
//! across the view, zoom towards the target. Near and far stay the scene's,
//! so `render --eye --target --up --fov` reproduces any view.

use glam::DVec3;
use shadelab::scene::camera::{Camera, Lens};

/// Degrees of orbit for a pixel of drag.
pub const DEGREES_PER_PIXEL: f64 = 0.4;

/// How much nearer one wheel step brings the eye (a factor on distance).
pub const ZOOM_STEP: f64 = 0.9;

/// The elevation an orbit stops at short of the poles, in degrees, where
/// `up` and the view direction would meet.
const POLE: f64 = 89.0;

/// The camera orbited by `azimuth` and `elevation` degrees about its target.
pub fn orbit(camera: &Camera, azimuth: f64, elevation: f64) -> Camera {
    let mut c = *camera;
    let (az, el) = c.angles();
    c.orbit(az + azimuth, (el + elevation).clamp(-POLE, POLE));
    c
}

/// The camera moved across the view by (`dx`, `dy`) pixels of a window
/// `height` pixels high: the point under the cursor at the target's depth
/// stays under it.
pub fn pan(camera: &Camera, dx: f64, dy: f64, height: u32) -> Camera {
    let mut c = *camera;
    let forward = c.target - c.eye;
    let distance = forward.length();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward).normalize();
    let view_height = match c.lens {
        Lens::Perspective { fov_y } => 2.0 * distance * (fov_y.to_radians() / 2.0).tan(),
        Lens::Orthographic { height } => height,
    };
    let per_pixel = view_height / f64::from(height.max(1));
    let shift: DVec3 = (-right * dx + up * dy) * per_pixel;
    c.eye += shift;
    c.target += shift;
    c
}

/// The camera `steps` wheel steps nearer the target (negative: farther);
/// an orthographic camera's view height shrinks instead. The eye never
/// reaches the target.
pub fn zoom(camera: &Camera, steps: f64) -> Camera {
    let mut c = *camera;
    let factor = ZOOM_STEP.powf(steps);
    match &mut c.lens {
        Lens::Perspective { .. } => {
            let to_eye = c.eye - c.target;
            let distance = (to_eye.length() * factor).max(c.near * 1e-3);
            c.eye = c.target + to_eye.normalize() * distance;
        }
        Lens::Orthographic { height } => *height = (*height * factor).max(1e-9),
    }
    c
}

/// The eye and target of `fitted` (the camera fitted to the scene) on
/// `camera`, with `camera`'s near and far.
pub fn fit(camera: &Camera, fitted: &Camera) -> Camera {
    Camera {
        eye: fitted.eye,
        target: fitted.target,
        lens: fitted.lens,
        ..*camera
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            lens: Lens::Perspective { fov_y: 90.0 },
            near: 0.1,
            far: 100.0,
            aspect: 1.0,
            clip: None,
        }
    }

    #[test]
    fn orbit_keeps_the_distance_and_stops_short_of_the_pole() {
        let c = orbit(&camera(), 90.0, 0.0);
        assert!(
            (c.eye - DVec3::new(5.0, 0.0, 0.0)).length() < 1e-12,
            "{:?}",
            c.eye
        );
        let c = orbit(&camera(), 0.0, 200.0);
        assert!(((c.eye - c.target).length() - 5.0).abs() < 1e-12);
        let (_, el) = c.angles();
        assert!((el - POLE).abs() < 1e-9, "{el}");
    }

    #[test]
    fn pan_moves_a_pixel_of_the_target_plane_per_pixel() {
        // fov 90 at distance 5: the view is 10 units high, 100 pixels.
        let c = pan(&camera(), 10.0, 0.0, 100);
        assert!(
            (c.eye - DVec3::new(-1.0, 0.0, 5.0)).length() < 1e-12,
            "{:?}",
            c.eye
        );
        assert!((c.target - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        let c = pan(&camera(), 0.0, 10.0, 100);
        assert!((c.target - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn zoom_scales_the_distance_and_is_undone_by_its_opposite() {
        let c = zoom(&camera(), 2.0);
        assert!((c.eye.z - 5.0 * 0.81).abs() < 1e-12);
        let back = zoom(&c, -2.0);
        assert!((back.eye - camera().eye).length() < 1e-12);
        assert_eq!((c.near, c.far), (0.1, 100.0), "near and far stay");
    }
}
