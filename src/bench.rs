//! Frame timing: a scene is prepared once (upload, pipelines), drawn a few
//! times to warm up, then drawn N times; each frame's GPU time comes from the
//! timestamp pair around its render pass and its wall time from the host
//! clock around record, submit and wait (no readback).

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::mesh::Mesh;
use crate::renderer::Renderer;
use crate::scene::Scene;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Stats {
    pub fn of(values: &[f64]) -> Stats {
        assert!(!values.is_empty(), "at least one sample");
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        };
        Stats {
            median,
            min: v[0],
            max: v[n - 1],
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bench {
    pub gpu_ms: Stats,
    pub wall_ms: Stats,
    pub frames: usize,
    pub triangles: usize,
    /// Pixels in the image.
    pub pixels: u64,
    /// Upload and pipeline creation, once.
    pub prepare_ms: f64,
}

/// Times `frames` frames of `scene` after `warmup` untimed ones.
pub fn run(
    renderer: &mut Renderer,
    scene: &Scene,
    meshes: &[Mesh],
    frames: usize,
    warmup: usize,
) -> Result<Bench> {
    let start = Instant::now();
    let prepared = renderer.prepare(scene, meshes)?;
    let prepare_ms = start.elapsed().as_secs_f64() * 1e3;
    for _ in 0..warmup {
        renderer.draw(&prepared)?;
    }
    let mut gpu = Vec::with_capacity(frames);
    let mut wall = Vec::with_capacity(frames);
    for _ in 0..frames.max(1) {
        let t = Instant::now();
        let g = renderer.draw(&prepared)?;
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        gpu.push(g.unwrap_or(f64::NAN));
    }
    Ok(Bench {
        gpu_ms: Stats::of(&gpu),
        wall_ms: Stats::of(&wall),
        frames: frames.max(1),
        triangles: prepared.triangles,
        pixels: u64::from(prepared.width) * u64::from(prepared.height),
        prepare_ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_by_hand() {
        let s = Stats::of(&[5.0, 1.0, 3.0]);
        assert_eq!((s.median, s.min, s.max), (3.0, 1.0, 5.0));
        assert_eq!(Stats::of(&[4.0, 1.0, 2.0, 3.0]).median, 2.5);
    }
}
