//! Reflection and refraction, one bounce, as both references trace them
//! (the lecture's "Advanced Shading"):
//!
//! colour = (1 - reflect - refract) lit + reflect R + refract T,
//!
//! where R is what the mirror-reflected view ray sees and T what the
//! refracted ray sees once it has passed through the object: Snell's law
//! in, through the solid, and out again, total internal reflection
//! reflecting inside. What a ray sees is the nearest other object's `lit`
//! colour there, seen along the ray, or the environment: no reflections
//! inside reflections. A plane is a thin sheet: its two faces are parallel,
//! so a ray leaves it in the direction it came.

use glam::DVec3;

use crate::material::Material;

/// Internal reflections a refracted ray may make before it is taken as
/// trapped (and sees black).
pub const MAX_INTERNAL: usize = 8;

/// GLSL's reflect: i - 2 (n.i) n.
pub fn reflect(i: DVec3, n: DVec3) -> DVec3 {
    i - 2.0 * n.dot(i) * n
}

/// GLSL's refract of unit `i` at unit normal `n` (facing against `i`) with
/// `eta` the ratio of the indices (from over to); None where the ray is
/// totally reflected.
pub fn refract(i: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let cos = n.dot(i);
    let k = 1.0 - eta * eta * (1.0 - cos * cos);
    (k >= 0.0).then(|| eta * i - (eta * cos + k.sqrt()) * n)
}

/// The colour of a point whose material is `m` and whose lit colour is
/// `lit`: the rays are traced only where the material has a share for them.
pub fn combine(
    m: &Material,
    lit: DVec3,
    reflected: impl FnOnce() -> DVec3,
    refracted: impl FnOnce() -> DVec3,
) -> DVec3 {
    let mut c = (1.0 - m.reflect - m.refract) * lit;
    if m.reflect > 0.0 {
        c += m.reflect * reflected();
    }
    if m.refract > 0.0 {
        c += m.refract * refracted();
    }
    c.clamp(DVec3::ZERO, DVec3::ONE)
}

/// The mirror direction of the unit view ray `i` at a point of unit
/// normal `n` (either side).
pub fn mirror(i: DVec3, n: DVec3) -> DVec3 {
    reflect(i, n).normalize()
}

/// The ray that leaves a solid of index `ior` entered at `p` (unit normal
/// `n`, outward; unit incident `i`): Snell's law in, then to each exit
/// `exit(origin, direction)` finds (the point, the outward unit normal
/// there), out by Snell's law again or, totally reflected, inside once
/// more. None if the solid has no exit or the ray stays trapped.
pub fn through_solid(
    p: DVec3,
    n: DVec3,
    i: DVec3,
    ior: f64,
    exit: &dyn Fn(DVec3, DVec3) -> Option<(DVec3, DVec3)>,
) -> Option<(DVec3, DVec3)> {
    // Entering from outside (or, the eye inside the solid, already in).
    let (mut origin, mut dir) = if n.dot(i) < 0.0 {
        (p, refract(i, n, 1.0 / ior)?.normalize())
    } else {
        (p, i)
    };
    for _ in 0..=MAX_INTERNAL {
        let (q, m) = exit(origin, dir)?;
        match refract(dir, -m, ior) {
            Some(out) => return Some((q, out.normalize())),
            None => {
                dir = reflect(dir, -m).normalize();
                origin = q;
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snell_by_hand() {
        // 45 degrees into glass: sin t = sin 45 / 1.5.
        let i = DVec3::new(1.0, -1.0, 0.0).normalize();
        let t = refract(i, DVec3::Y, 1.0 / 1.5).unwrap();
        let sin_t = (0.5f64.sqrt() / 1.5).min(1.0);
        assert!((t.x - sin_t).abs() < 1e-12, "{t}");
        assert!((t.length() - 1.0).abs() < 1e-12);
        // Out of glass past the critical angle (41.8 degrees): reflected.
        assert!(refract(i, DVec3::Y, 1.5).is_none());
        // ior 1 leaves the ray as it is.
        assert!((refract(i, DVec3::Y, 1.0).unwrap() - i).length() < 1e-12);
    }

    #[test]
    fn a_ray_through_a_sphere_by_hand() {
        // A unit sphere at the origin; a ray along -z at height h meets it
        // at angle a (sin a = h) and leaves deviated by 2 (a - t), where
        // sin t = sin a / ior (the lecture's two refractions).
        let (h, ior) = (0.5f64, 1.5f64);
        let p = DVec3::new(0.0, h, (1.0 - h * h).sqrt());
        let exit = |o: DVec3, d: DVec3| {
            let b = o.dot(d);
            let c = o.dot(o) - 1.0;
            let t = -b + (b * b - c).max(0.0).sqrt();
            let q = o + t * d;
            Some((q, q.normalize()))
        };
        let (_, out) = through_solid(p, p, -DVec3::Z, ior, &exit).unwrap();
        let (a, t) = (h.asin(), (h / ior).asin());
        let deviation = out.angle_between(-DVec3::Z);
        assert!((deviation - 2.0 * (a - t)).abs() < 1e-12, "{deviation}");
        assert!(out.y < 0.0, "bent towards the axis");
    }

    #[test]
    fn the_mix_keeps_to_the_material_shares() {
        let m = Material {
            reflect: 0.25,
            refract: 0.5,
            ..Material::default()
        };
        let c = combine(&m, DVec3::splat(0.4), || DVec3::X, || DVec3::Y);
        assert!((c - DVec3::new(0.1 + 0.25, 0.1 + 0.5, 0.1)).length() < 1e-12);
    }
}
