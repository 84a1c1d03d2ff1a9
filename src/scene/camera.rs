//! The camera: view (look-at) and projection matrices in f64, with Vulkan's
//! clip space (Y down, depth 0..1) folded into the projection so images come
//! out upright as OpenGL's do. Normals go to eye space by the inverse
//! transpose of the model-view matrix (lecture: "Normal Transformation").

use glam::{DMat3, DMat4, DVec3, DVec4};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lens {
    /// Vertical field of view in degrees.
    Perspective { fov_y: f64 },
    /// Height of the view volume in world units.
    Orthographic { height: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    pub lens: Lens,
    pub near: f64,
    pub far: f64,
    /// Width over height of the image.
    pub aspect: f64,
    /// A world-space plane (a, b, c, d: a x + b y + c z + d = 0, the kept
    /// side positive) that replaces the near plane: what lies behind it is
    /// clipped. The view from a mirrored camera keeps only what is in front
    /// of the mirror this way.
    pub clip: Option<DVec4>,
}

/// `projection` (Vulkan clip space, depth 0..1) with its near plane moved
/// onto the eye-space `plane` (kept side positive, the eye behind it):
/// depth z = plane . v scaled so that the far corner of the view volume on
/// the kept side still maps to depth 1 (E. Lengyel's oblique near-plane
/// clipping, for depth 0..1).
fn oblique(projection: DMat4, plane: DVec4) -> DMat4 {
    let rows = projection.transpose();
    let inverse = projection.inverse();
    // The view volume's corner farthest along the plane's normal.
    let corner = inverse
        * DVec4::new(
            if plane.x >= 0.0 { 1.0 } else { -1.0 },
            if plane.y >= 0.0 { -1.0 } else { 1.0 },
            1.0,
            1.0,
        );
    let along = plane.dot(corner);
    if along.abs() < 1e-300 || !along.is_finite() {
        return projection;
    }
    let z = plane * (rows.w_axis.dot(corner) / along);
    DMat4::from_cols(rows.x_axis, rows.y_axis, z, rows.w_axis).transpose()
}

/// An object's matrices for one camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transforms {
    /// Object to clip space (Vulkan conventions).
    pub mvp: DMat4,
    /// Object to eye space.
    pub model_view: DMat4,
    /// Object-space normals to eye space: (M^-1)^T of the model-view's upper 3x3.
    pub normal: DMat3,
}

impl Camera {
    pub fn view(&self) -> DMat4 {
        DMat4::look_at_rh(self.eye, self.target, self.up)
    }

    /// Eye space to Vulkan clip space: right-handed eye space looking down -Z,
    /// depth mapped to 0..1, and Y negated because Vulkan's framebuffer Y points down.
    pub fn projection(&self) -> DMat4 {
        let gl_like = match self.lens {
            Lens::Perspective { fov_y } => {
                DMat4::perspective_rh(fov_y.to_radians(), self.aspect, self.near, self.far)
            }
            Lens::Orthographic { height } => {
                let (h, w) = (height / 2.0, height * self.aspect / 2.0);
                DMat4::orthographic_rh(-w, w, -h, h, self.near, self.far)
            }
        };
        let vulkan = DMat4::from_diagonal(DVec4::new(1.0, -1.0, 1.0, 1.0)) * gl_like;
        match self.clip {
            Some(plane) => oblique(vulkan, self.view().inverse().transpose() * plane),
            None => vulkan,
        }
    }

    /// The camera moved along its viewing direction and across it, so that
    /// `points` (world space) fill the view: their projection is centred and
    /// reaches the frame's nearer edges, less `margin` (1.1: a tenth of the
    /// frame's half-size left each side), whatever the aspect. Perspective:
    /// the eye is placed where every point lies within the narrowed frustum
    /// and the extreme points touch it; orthographic: the view height is set
    /// to hold the points' box. Near and far close in around the points.
    /// Nothing changes for no points.
    pub fn fit(&mut self, points: impl Iterator<Item = DVec3>, margin: f64) {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let (kx, ky) = match self.lens {
            Lens::Perspective { fov_y } => {
                let t = (fov_y.to_radians() / 2.0).tan();
                (t * self.aspect / margin, t / margin)
            }
            Lens::Orthographic { .. } => (0.0, 0.0),
        };
        // Per axis: the lowest and highest of x - k z and x + k z (for an
        // orthographic camera, k = 0: the box), and the depth range.
        let points: Vec<DVec3> = points
            .map(|p| DVec3::new(p.dot(right), p.dot(up), p.dot(forward)))
            .collect();
        let mut b = [f64::INFINITY, f64::NEG_INFINITY].repeat(4);
        let (mut near, mut far) = (f64::INFINITY, f64::NEG_INFINITY);
        for &DVec3 { x, y, z } in &points {
            for (k, v) in [x - kx * z, x + kx * z, y - ky * z, y + ky * z]
                .into_iter()
                .enumerate()
            {
                b[2 * k] = b[2 * k].min(v);
                b[2 * k + 1] = b[2 * k + 1].max(v);
            }
            (near, far) = (near.min(z), far.max(z));
        }
        if !near.is_finite() {
            return;
        }
        // Each point's ray within the frustum: |x - u| <= kx (z - w). The
        // extreme rays touch it where u - kx w = max(x - kx z) and
        // u + kx w = min(x + kx z).
        let (ax, bx, ay, by) = (b[1], b[2], b[5], b[6]);
        let (u, v, w) = match &mut self.lens {
            Lens::Perspective { .. } => {
                let w = ((bx - ax) / (2.0 * kx)).min((by - ay) / (2.0 * ky));
                // The tighter axis is centred by its touching points; the
                // other is centred where its extreme slopes balance.
                let u = centre(&points, w, |p| p.x, ax + kx * w, bx - kx * w);
                let v = centre(&points, w, |p| p.y, ay + ky * w, by - ky * w);
                (u, v, w)
            }
            Lens::Orthographic { height } => {
                // k = 0: b[0..2] is x's range, b[4..6] y's.
                let (x0, x1, y0, y1) = (b[0], b[1], b[4], b[5]);
                let h = ((y1 - y0).max((x1 - x0) / self.aspect) * margin).max(1e-12);
                *height = h;
                let depth = far - near;
                ((x0 + x1) / 2.0, (y0 + y1) / 2.0, near - depth.max(h))
            }
        };
        // Not nearer than 1e-12: eye-space distances under about 1e-15
        // square to under the shaders' 1e-30, where `safe_normalize` gives
        // zero.
        let reach = (far - w).max(1e-12);
        self.eye = right * u + up * v + forward * w;
        self.target = self.eye + forward * ((near + far) / 2.0 - w).max(reach / 2.0);
        self.far = reach * 1.01;
        self.near = ((near - w) * 0.99).max(self.far / 1e5);
    }

    /// The eye moved about the target: `azimuth` degrees about `up` (from
    /// the side the default eye sees, +Z for up = +Y; 90 is +X) and
    /// `elevation` degrees above the plane across `up`, at the current
    /// distance.
    pub fn orbit(&mut self, azimuth: f64, elevation: f64) {
        let distance = (self.eye - self.target).length();
        let (up, front, side) = self.orbit_frame();
        let (az, el) = (azimuth.to_radians(), elevation.to_radians());
        let around = front * az.cos() + side * az.sin();
        self.eye = self.target + (around * el.cos() + up * el.sin()) * distance;
    }

    /// The eye's azimuth and elevation in degrees, as `orbit` takes them:
    /// `orbit(angles())` leaves the eye where it is (an eye straight along
    /// `up` has azimuth 0).
    pub fn angles(&self) -> (f64, f64) {
        let (up, front, side) = self.orbit_frame();
        let to_eye = (self.eye - self.target).normalize_or_zero();
        let el = to_eye.dot(up).clamp(-1.0, 1.0).asin();
        let around = to_eye - up * to_eye.dot(up);
        let az = if around.length() > 1e-12 {
            around.dot(side).atan2(around.dot(front))
        } else {
            0.0
        };
        (az.to_degrees(), el.to_degrees())
    }

    /// `orbit`'s axes: up, the front the azimuth is measured from (+Z for
    /// up = +Y), and the side at azimuth 90.
    fn orbit_frame(&self) -> (DVec3, DVec3, DVec3) {
        let up = self.up.normalize();
        let reference = if DVec3::Z.cross(up).length() > 1e-6 {
            DVec3::Z
        } else {
            DVec3::X
        };
        let front = (reference - up * reference.dot(up)).normalize();
        (up, front, up.cross(front))
    }

    /// The eye turned `degrees` about the `up` axis through the target,
    /// counter-clockwise seen from above: a turntable's next frame.
    pub fn turn(&mut self, degrees: f64) {
        let turn = glam::DQuat::from_axis_angle(self.up.normalize(), degrees.to_radians());
        self.eye = self.target + turn * (self.eye - self.target);
    }

    pub fn transforms(&self, model: &DMat4) -> Transforms {
        let model_view = self.view() * *model;
        Transforms {
            mvp: self.projection() * model_view,
            model_view,
            normal: normal_matrix(&model_view),
        }
    }
}

/// The offset `u` across the view, within `lo..=hi` (where every point is
/// in the frame), at which the points' steepest slopes `(x - u) / (z - w)`
/// either way are equal and opposite: the projection centred on that axis.
fn centre(points: &[DVec3], w: f64, x: impl Fn(&DVec3) -> f64, lo: f64, hi: f64) -> f64 {
    let balance = |u: f64| {
        let (mut most, mut least) = (f64::NEG_INFINITY, f64::INFINITY);
        for p in points {
            let slope = (x(p) - u) / (p.z - w).max(1e-300);
            (most, least) = (most.max(slope), least.min(slope));
        }
        most + least
    };
    // The balance falls as u grows: bisect.
    let (mut lo, mut hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    for _ in 0..64 {
        let mid = (lo + hi) / 2.0;
        if balance(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi) / 2.0
}

/// The inverse transpose of the upper 3x3 of `m`: what keeps normals
/// perpendicular to transformed tangents (`well_scaled`).
pub fn normal_matrix(m: &DMat4) -> DMat3 {
    well_scaled(DMat3::from_mat4(*m).inverse().transpose())
}

/// A matrix that transforms normals, times a power of two that brings its
/// largest entry near 1 (within a factor of sqrt 2) where it is beyond
/// about 2^±10.5; left as it is otherwise, bit for bit. Normals are
/// normalised after it, so only their direction counts; without it a model
/// scaled by 1e17 would have normals of length 1e-17, which square to under
/// the shaders' 1e-30 and read as zero.
pub fn well_scaled(m: DMat3) -> DMat3 {
    let largest = m.abs().to_cols_array().into_iter().fold(0.0, f64::max);
    if !(largest.is_finite() && largest > 0.0) {
        return m;
    }
    let k = largest.log2().round();
    if k.abs() <= 10.0 {
        m
    } else {
        m * 2f64.powi(-(k as i32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_matrices_are_brought_to_unit_scale_by_a_power_of_two() {
        let rotated = DMat3::from_rotation_y(0.3) * DMat3::from_diagonal(DVec3::new(2.0, 0.5, 3.0));
        assert_eq!(
            well_scaled(rotated),
            rotated,
            "ordinary scales kept bit for bit"
        );
        for scale in [1e-17, 1e17, 1e-300] {
            let m = rotated * scale;
            let w = well_scaled(m);
            let largest = w.abs().to_cols_array().into_iter().fold(0.0, f64::max);
            assert!((0.5..=2.0).contains(&largest), "{scale}: {largest}");
            let n = DVec3::new(0.2, -0.7, 0.4);
            let (a, b) = ((rotated * n).normalize(), (w * n).normalize());
            assert!(a.distance(b) < 1e-15, "{scale}: the direction is kept");
        }
        assert_eq!(well_scaled(DMat3::ZERO), DMat3::ZERO);
    }

    /// `fit` frames the points' projection: centred, every point inside
    /// the frame less the margin, and the extreme points on it along the
    /// tighter axis; depth 0..1 holds them all.
    #[test]
    fn fit_frames_the_projected_points() {
        // A long bar, seen from above and to the side, in a wide image.
        let bar: Vec<DVec3> = (0..8)
            .map(|k| {
                DVec3::new(
                    if k & 1 == 0 { -3.0 } else { 3.0 },
                    f64::from(k >> 1 & 1) * 0.5,
                    f64::from(k >> 2) * 0.5 + 1.0,
                )
            })
            .collect();
        for lens in [
            Lens::Perspective { fov_y: 40.0 },
            Lens::Orthographic { height: 1.0 },
        ] {
            for aspect in [2.0, 0.5] {
                let mut c = Camera {
                    aspect,
                    eye: DVec3::new(2.0, 3.0, 9.0),
                    ..camera(lens)
                };
                let before = (c.target - c.eye).normalize();
                c.fit(bar.iter().copied(), 1.1);
                let after = (c.target - c.eye).normalize();
                assert!(
                    before.distance(after) < 1e-12,
                    "the viewing direction is kept"
                );
                let clip = c.projection() * c.view();
                let ndc: Vec<DVec3> = bar.iter().map(|p| clip.project_point3(*p)).collect();
                let (x0, x1) = ndc
                    .iter()
                    .fold((1e9, -1e9), |(a, b), p| (p.x.min(a), p.x.max(b)));
                let (y0, y1) = ndc
                    .iter()
                    .fold((1e9, -1e9), |(a, b), p| (p.y.min(a), p.y.max(b)));
                let limit = 1.0 / 1.1 + 1e-9;
                assert!(
                    x1 <= limit && -x0 <= limit && y1 <= limit && -y0 <= limit,
                    "{lens:?} {aspect}: {x0}..{x1}, {y0}..{y1}"
                );
                let fills = (x1 - x0).max(y1 - y0);
                assert!(fills > 2.0 / 1.1 - 1e-6, "{lens:?} {aspect}: fills {fills}");
                assert!(
                    (x0 + x1).abs() < 1e-9 && (y0 + y1).abs() < 1e-9,
                    "centred: {x0}..{x1}, {y0}..{y1}"
                );
                assert!(ndc.iter().all(|p| (0.0..=1.0).contains(&p.z)), "{ndc:?}");
            }
        }
    }

    fn camera(lens: Lens) -> Camera {
        Camera {
            clip: None,
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            lens,
            near: 1.0,
            far: 10.0,
            aspect: 1.0,
        }
    }

    #[test]
    fn projection_gives_vulkan_clip_space() {
        for lens in [
            Lens::Perspective { fov_y: 90.0 },
            Lens::Orthographic { height: 4.0 },
        ] {
            let c = camera(lens);
            let vp = c.projection() * c.view();
            let ndc = |p: DVec3| {
                let q = vp * p.extend(1.0);
                q.truncate() / q.w
            };
            // Near plane maps to depth 0, far to depth 1.
            assert!(ndc(DVec3::new(0.0, 0.0, 4.0)).z.abs() < 1e-12, "{lens:?}");
            assert!(
                (ndc(DVec3::new(0.0, 0.0, -5.0)).z - 1.0).abs() < 1e-12,
                "{lens:?}"
            );
            // World up is framebuffer up, which is Vulkan's -Y.
            assert!(ndc(DVec3::new(0.0, 1.0, 0.0)).y < 0.0, "{lens:?}");
            assert!(ndc(DVec3::new(1.0, 0.0, 0.0)).x > 0.0, "{lens:?}");
        }
    }

    /// Lecture, "Normal Transformation": N' = (M^-1)^T N keeps N' . T' = 0; the
    /// plain model-view matrix does not once the scale is non-uniform.
    #[test]
    fn inverse_transpose_keeps_normals_perpendicular_and_plain_matrix_does_not() {
        let model = DMat4::from_rotation_y(0.4) * DMat4::from_scale(DVec3::new(3.0, 1.0, 0.5));
        let c = camera(Lens::Perspective { fov_y: 45.0 });
        let t = c.transforms(&model);
        let mv3 = DMat3::from_mat4(t.model_view);
        // A point on the unit sphere, its normal, and two tangents there.
        let p = DVec3::new(0.48, 0.6, 0.64);
        let n = p;
        let t1 = n.cross(DVec3::Z).normalize();
        let t2 = n.cross(t1);
        let n_good = (t.normal * n).normalize();
        let n_bad = (mv3 * n).normalize();
        let mut worst_bad: f64 = 0.0;
        for tangent in [t1, t2] {
            let t_eye = (mv3 * tangent).normalize();
            assert!(n_good.dot(t_eye).abs() < 1e-12);
            worst_bad = worst_bad.max(n_bad.dot(t_eye).abs());
        }
        // The plain matrix tilts the normal by tens of degrees here.
        assert!(
            worst_bad > 0.3,
            "plain model-view normal off by only {worst_bad}"
        );
        // And the good normal is the ellipsoid's analytic one: grad(x^2/a^2 + ...).
        let world = DMat3::from_mat4(c.view()).transpose() * n_good;
        let q = DMat3::from_mat4(model) * p; // the surface point in world space
        let local = DMat3::from_rotation_y(0.4).transpose() * q;
        let grad = DVec3::new(local.x / 9.0, local.y, local.z / 0.25);
        let grad_world = (DMat3::from_rotation_y(0.4) * grad).normalize();
        assert!((world - grad_world).length() < 1e-12);
    }
}
