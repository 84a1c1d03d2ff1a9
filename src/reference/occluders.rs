//! A scene's triangles in eye space, in a bounding volume hierarchy, for
//! the CPU reference's exact rays: whether a shadow ray's segment meets a
//! shadow-casting one (`Occluders::of`), and where a reflected or refracted
//! ray first meets any object (`Occluders::all`, `nearest`).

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

/// One triangle: its eye-space corners, their unit normals, its object.
struct Tri {
    p: [DVec3; 3],
    n: [DVec3; 3],
    object: usize,
}

/// Where a ray first meets a triangle: the object, the eye-space point and
/// the unit normal interpolated there.
pub struct Hit {
    pub object: usize,
    pub point: DVec3,
    pub normal: DVec3,
}

pub struct Occluders {
    triangles: Vec<Tri>,
    nodes: Vec<Node>,
}

impl Occluders {
    /// The eye-space triangles of every object with `cast_shadows`.
    pub fn of(scene: &Scene, meshes: &[Mesh]) -> Occluders {
        Self::build(scene, meshes, &|o| o.cast_shadows)
    }

    /// The eye-space triangles of every object.
    pub fn all(scene: &Scene, meshes: &[Mesh]) -> Occluders {
        Self::build(scene, meshes, &|_| true)
    }

    fn build(
        scene: &Scene,
        meshes: &[Mesh],
        keep: &dyn Fn(&crate::scene::Object) -> bool,
    ) -> Occluders {
        let mut triangles = Vec::new();
        for (object, (o, m)) in scene.objects.iter().zip(meshes).enumerate() {
            if !keep(o) {
                continue;
            }
            let t = scene.transforms(o);
            let eye: Vec<DVec3> = m
                .positions
                .iter()
                .map(|p| t.model_view.transform_point3(*p))
                .collect();
            let normals: Vec<DVec3> = m
                .normals
                .iter()
                .map(|n| super::lighting::safe_normalize(t.normal * *n))
                .collect();
            triangles.extend(m.triangles().map(|k| Tri {
                p: k.map(|k| eye[k]),
                n: k.map(|k| normals[k]),
                object,
            }));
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
            .flat_map(|t| t.p)
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p), hi.max(p))
            });
        self.nodes[i].lo = lo;
        self.nodes[i].hi = hi;
        if count <= LEAF {
            return;
        }
        let axis = (hi - lo).max_position();
        let centre = |t: &Tri| (t.p[0] + t.p[1] + t.p[2])[axis];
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
                .any(|t| hits(&t.p, p, d).is_some_and(|t| t > t_min && t < t_max));
            if hit {
                return true;
            }
        }
        false
    }
}

impl Occluders {
    /// Where the ray `p + t d` (t > `t_min`) first meets a triangle of an
    /// object `keep` accepts, with the normal interpolated there.
    pub fn nearest(
        &self,
        p: DVec3,
        d: DVec3,
        t_min: f64,
        keep: &dyn Fn(usize) -> bool,
    ) -> Option<Hit> {
        let inv = d.recip();
        let mut best: Option<(f64, &Tri)> = None;
        let mut stack = if self.nodes.is_empty() {
            vec![]
        } else {
            vec![0usize]
        };
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            let (a, b) = ((n.lo - p) * inv, (n.hi - p) * inv);
            let near = a.min(b).max_element().max(t_min);
            let far = a
                .max(b)
                .min_element()
                .min(best.map_or(f64::INFINITY, |b| b.0));
            if near > far {
                continue;
            }
            if n.count == 0 {
                stack.extend([n.first, n.first + 1]);
                continue;
            }
            for tri in &self.triangles[n.first..n.first + n.count] {
                if !keep(tri.object) {
                    continue;
                }
                if let Some(t) = hits(&tri.p, p, d).filter(|t| *t > t_min) {
                    if best.is_none_or(|b| t < b.0) {
                        best = Some((t, tri));
                    }
                }
            }
        }
        best.map(|(t, tri)| {
            let point = p + t * d;
            // Barycentric weights of the point, for the normal.
            let (e1, e2, q) = (tri.p[1] - tri.p[0], tri.p[2] - tri.p[0], point - tri.p[0]);
            let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
            let (q1, q2) = (q.dot(e1), q.dot(e2));
            let det = (d11 * d22 - d12 * d12).max(1e-300);
            let v = (d22 * q1 - d12 * q2) / det;
            let w = (d11 * q2 - d12 * q1) / det;
            let normal = tri.n[0] * (1.0 - v - w) + tri.n[1] * v + tri.n[2] * w;
            Hit {
                object: tri.object,
                point,
                normal: super::lighting::safe_normalize(normal),
            }
        })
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
