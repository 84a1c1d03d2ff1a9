//! The shadow-casting triangles of a scene in eye space, in a bounding
//! volume hierarchy, for the CPU reference's exact shadow rays: whether a
//! segment meets any of them.

use glam::DVec3;

use crate::light::EyeLight;
use crate::mesh::Mesh;
use crate::Scene;

/// Triangles per leaf.
const LEAF: usize = 4;

struct Node {
    lo: DVec3,
    hi: DVec3,
    /// A leaf: `first..first + count` of `Occluders::triangles`; else the
    /// children are `first` and `first + 1` of `nodes`.
    first: usize,
    count: usize,
}

pub struct Occluders {
    triangles: Vec<[DVec3; 3]>,
    nodes: Vec<Node>,
}

impl Occluders {
    /// The eye-space triangles of every object with `cast_shadows`.
    pub fn of(scene: &Scene, meshes: &[Mesh]) -> Occluders {
        let mut triangles = Vec::new();
        for (o, m) in scene.objects.iter().zip(meshes) {
            if !o.cast_shadows {
                continue;
            }
            let model_view = scene.camera.view() * o.transform;
            let eye: Vec<DVec3> = m
                .positions
                .iter()
                .map(|p| model_view.transform_point3(*p))
                .collect();
            triangles.extend(m.triangles().map(|t| t.map(|k| eye[k])));
        }
        let mut o = Occluders {
            triangles,
            nodes: Vec::new(),
        };
        if !o.triangles.is_empty() {
            o.nodes.push(Node {
                lo: DVec3::ZERO,
                hi: DVec3::ZERO,
                first: 0,
                count: o.triangles.len(),
            });
            o.split(0);
        }
        o
    }

    /// Bounds node `i` and splits it at the median of its longest axis.
    fn split(&mut self, i: usize) {
        let (first, count) = (self.nodes[i].first, self.nodes[i].count);
        let tris = &mut self.triangles[first..first + count];
        let (lo, hi) = tris
            .iter()
            .flatten()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        self.nodes[i].lo = lo;
        self.nodes[i].hi = hi;
        if count <= LEAF {
            return;
        }
        let axis = (hi - lo).max_position();
        let centre = |t: &[DVec3; 3]| (t[0] + t[1] + t[2])[axis];
        tris.select_nth_unstable_by(count / 2, |a, b| centre(a).total_cmp(&centre(b)));
        let children = self.nodes.len();
        for (f, c) in [(first, count / 2), (first + count / 2, count - count / 2)] {
            self.nodes.push(Node {
                lo: DVec3::ZERO,
                hi: DVec3::ZERO,
                first: f,
                count: c,
            });
        }
        self.nodes[i].first = children;
        self.nodes[i].count = 0;
        self.split(children);
        self.split(children + 1);
    }

    /// Whether a triangle meets the segment from eye-space `p` to the light
    /// (the ray towards it, for a directional light). Hits nearer `p` than
    /// `start` (the surface `p` lies on) do not count.
    pub fn block(&self, p: DVec3, light: &EyeLight, start: f64) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let (d, t_max) = if light.directional {
            (light.position, f64::INFINITY)
        } else {
            (light.position - p, 1.0)
        };
        let t_min = start / d.length().max(1e-300);
        let inv = d.recip();
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            // Slab test; a NaN from 0 * inf compares false and keeps the box.
            let (a, b) = ((n.lo - p) * inv, (n.hi - p) * inv);
            let near = a.min(b).max_element().max(t_min);
            let far = a.max(b).min_element().min(t_max);
            if near > far {
                continue;
            }
            if n.count == 0 {
                stack.extend([n.first, n.first + 1]);
                continue;
            }
            let hit = self.triangles[n.first..n.first + n.count]
                .iter()
                .any(|t| hits(t, p, d).is_some_and(|t| t > t_min && t < t_max));
            if hit {
                return true;
            }
        }
        false
    }
}

/// The ray parameter where `p + t d` meets triangle `tri` (Moller-Trumbore,
/// both sides).
fn hits(tri: &[DVec3; 3], p: DVec3, d: DVec3) -> Option<f64> {
    let (e1, e2) = (tri[1] - tri[0], tri[2] - tri[0]);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = p - tri[0];
    let u = s.dot(h) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) / det)
}
