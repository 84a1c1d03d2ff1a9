//! The work budget: how many triangles a scene may build, checked from
//! each object's analytic triangle count (or, for an OBJ file, its own
//! count) before anything is allocated, so no combination of values that
//! are each in range (`subdivide` on a fine plane, thousands of segments
//! on many spheres) can grow the process until the machine kills it.

use crate::error::{Error, Result};
use crate::scene::{MeshSource, Object, Surface};

/// The most triangles one scene builds, whatever the host has.
pub const MAX_TRIANGLES: u64 = 1 << 23;

/// Host bytes one built triangle may cost: a flat mesh has three vertices
/// of its own, each an f64 position and normal, and three u32 indices; the
/// f32 upload and the CPU reference's copies come on top, so budget twice.
pub const HOST_BYTES_PER_TRIANGLE: u64 = 2 * (3 * 48 + 12);

/// The triangles a scene may build here: `MAX_TRIANGLES`, or fewer when
/// the host's available memory would not hold them.
pub fn triangle_limit() -> u64 {
    let host = available_host_bytes().map_or(u64::MAX, |b| b / 2 / HOST_BYTES_PER_TRIANGLE);
    MAX_TRIANGLES.min(host)
}

/// `MemAvailable` from /proc/meminfo, where there is one.
fn available_host_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// Triangles of the source before subdivision; `None` for an OBJ file,
/// whose count is known once it is read.
pub fn source_triangles(object: &Object) -> Option<u64> {
    if object.surface == Surface::RayCast {
        return Some(80);
    }
    Some(match object.mesh {
        MeshSource::Sphere { segments } => {
            let stacks = u64::from((segments / 2).max(2));
            2 * u64::from(segments.max(3)) * (stacks - 1)
        }
        MeshSource::Torus { segments } => {
            2 * u64::from(segments.max(3)) * u64::from((segments / 2).max(3))
        }
        MeshSource::Plane { subdivisions } => 2 * u64::from(subdivisions.max(1)).pow(2),
        MeshSource::Cube => 12,
        MeshSource::File { .. } => return None,
    })
}

/// Triangles after `subdivide` levels (each splits a triangle in four), saturating.
pub fn subdivided(triangles: u64, levels: u32) -> u64 {
    triangles.saturating_mul(4u64.saturating_pow(levels))
}

/// Fails, at the object's place, when its `triangles` would take the
/// scene past `limit` with `used` already built.
pub fn check(object: &Object, triangles: u64, used: u64, limit: u64) -> Result<()> {
    if used.saturating_add(triangles) <= limit {
        return Ok(());
    }
    let what = match object.subdivide {
        0 => format!("{} makes {triangles} triangles", object.mesh.describe()),
        k => format!(
            "{} with subdivide = {k} makes {triangles} triangles",
            object.mesh.describe()
        ),
    };
    let context = if used > 0 {
        format!(" after the {used} of the objects before it")
    } else {
        String::new()
    };
    Err(Error::input(
        object.at.clone(),
        format!(
            "{what}{context}: over the budget of {limit} triangles a scene may build here \
             (fewer segments, subdivisions or subdivide levels)"
        ),
    ))
}
