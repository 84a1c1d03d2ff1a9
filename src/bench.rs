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
    /// The triangles drawn: `triangles` less those the host left out
    /// (back faces and triangles that cover no pixel centre, `mesh::drawn`).
    pub triangles_sent: usize,
    /// Pixels in the image.
    pub pixels: u64,
    /// Upload and pipeline creation, once.
    pub prepare_ms: f64,
    /// GPU time of the views cube maps and planar reflectors were rendered
    /// from while preparing (0 without them).
    pub views_gpu_ms: f64,
}

/// Times `frames` frames of `scene` after `warmup` untimed ones.
pub fn run(
    renderer: &mut Renderer,
    scene: &Scene,
    meshes: &[Mesh],
    frames: usize,
    warmup: usize,
) -> Result<Bench> {
    Ok(interleaved(renderer, &[(scene, meshes)], frames, warmup)?.remove(0))
}

/// Times several scenes side by side: frame k of every scene is drawn before
/// frame k + 1 of any, so a noisy machine slows them all alike and their
/// medians compare fairly.
pub fn interleaved(
    renderer: &mut Renderer,
    scenes: &[(&Scene, &[Mesh])],
    frames: usize,
    warmup: usize,
) -> Result<Vec<Bench>> {
    interleaved_reporting(renderer, scenes, frames, warmup, |_| {})
}

/// `interleaved`, telling `phase` as each of its three phases begins
/// (preparing, warming up, timing), for a command's progress.
pub fn interleaved_reporting(
    renderer: &mut Renderer,
    scenes: &[(&Scene, &[Mesh])],
    frames: usize,
    warmup: usize,
    mut phase: impl FnMut(&str),
) -> Result<Vec<Bench>> {
    let frames = frames.max(1);
    let frames_of = |n: usize| {
        if n == 1 {
            "1 frame".to_string()
        } else {
            format!("{n} frames")
        }
    };
    let scenes_of = if scenes.len() == 1 {
        "1 scene".to_string()
    } else {
        format!("{} scenes", scenes.len())
    };
    phase(&format!("prepare {scenes_of}"));
    let mut prepared = Vec::new();
    let mut prepare_ms = Vec::new();
    for (scene, meshes) in scenes {
        let start = Instant::now();
        prepared.push(renderer.prepare(scene, meshes)?);
        prepare_ms.push(start.elapsed().as_secs_f64() * 1e3);
    }
    phase(&format!("warm up: {} each", frames_of(warmup)));
    for p in &prepared {
        for _ in 0..warmup {
            renderer.draw(p)?;
        }
    }
    phase(&format!("time {} each, interleaved", frames_of(frames)));
    let mut gpu = vec![Vec::with_capacity(frames); scenes.len()];
    let mut wall = vec![Vec::with_capacity(frames); scenes.len()];
    for _ in 0..frames {
        for (k, p) in prepared.iter().enumerate() {
            let t = Instant::now();
            let g = renderer.draw(p)?;
            wall[k].push(t.elapsed().as_secs_f64() * 1e3);
            gpu[k].push(g.unwrap_or(f64::NAN));
        }
    }
    Ok(prepared
        .iter()
        .enumerate()
        .map(|(k, p)| Bench {
            gpu_ms: Stats::of(&gpu[k]),
            wall_ms: Stats::of(&wall[k]),
            frames,
            triangles: p.triangles,
            triangles_sent: p.triangles_sent,
            pixels: u64::from(p.width) * u64::from(p.height),
            prepare_ms: prepare_ms[k],
            views_gpu_ms: p.views_gpu_ms,
        })
        .collect())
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
