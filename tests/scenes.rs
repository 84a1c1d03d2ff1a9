//! Every bundled scene renders in every shading mode with validation on and
//! zero messages (the renderer's drop checks them), at a quarter of its size.

mod common;

use shadelab::scene::Shading;
use shadelab::Scene;

pub fn bundled_scenes() -> Vec<std::path::PathBuf> {
    let mut scenes: Vec<_> = std::fs::read_dir("scenes")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    scenes
}

#[test]
fn every_scene_renders_in_every_mode_without_validation_messages() {
    let scenes = bundled_scenes();
    assert!(
        scenes.len() >= 14,
        "the lecture's pictures each have a scene"
    );
    let Some(mut r) = common::renderer() else {
        return;
    };
    for path in &scenes {
        let mut scene = Scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        let (w, h) = (scene.output.width / 4, scene.output.height / 4);
        scene.set_size(Some(w), Some(h)).unwrap();
        for shading in Shading::ALL {
            scene.set_shading(shading);
            let image = r.render_scene(&scene);
            let lit = image
                .rgba
                .chunks_exact(4)
                .filter(|p| p[..3] != [0, 0, 0])
                .count();
            eprintln!(
                "{}: {}: {} triangles, {lit} non-black pixels",
                path.display(),
                shading.name(),
                image.triangles
            );
            assert!(
                lit > 0,
                "{} rendered black in {} shading",
                path.display(),
                shading.name()
            );
        }
    }
}

/// The bundled scenes are framed: a floor meant to reach the image's
/// bottom edge reaches it (no strip of background below it), and a subject
/// is not cut by the frame yet fills it along one axis. Quarter size, Phong
/// shading.
#[test]
fn bundled_scenes_are_framed() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let render = |r: &mut common::Checked, name: &str| {
        let mut scene = Scene::load(std::path::Path::new(&format!("scenes/{name}.toml"))).unwrap();
        let (w, h) = (scene.output.width / 4, scene.output.height / 4);
        scene.set_size(Some(w), Some(h)).unwrap();
        scene.set_shading(Shading::Phong);
        let background = (scene.output.background * 255.0).round().as_uvec3();
        let image = r.render_scene(&scene);
        let covered = move |x: u32, y: u32| {
            let p = &image.rgba[4 * (y * w + x) as usize..][..3];
            p != [background.x as u8, background.y as u8, background.z as u8]
        };
        (w, h, covered)
    };
    // Floors that run to the bottom edge.
    for name in [
        "light-directional",
        "light-point",
        "gouraud-misses-highlight",
        "gouraud-highlight-subdivided",
        "several-lights",
        "shadow-materials",
        "reflect-grazing",
    ] {
        let (w, h, covered) = render(&mut r, name);
        let bare = (0..w).filter(|&x| !covered(x, h - 1)).count();
        assert_eq!(
            bare, 0,
            "{name}: {bare} of {w} bottom-row pixels show no floor"
        );
    }
    // Subjects inside the frame: the border columns are background.
    for name in ["non-uniform-scale", "materials-grid"] {
        let (w, h, covered) = render(&mut r, name);
        for x in [0, w - 1] {
            assert!((0..h).all(|y| !covered(x, y)), "{name}: cut at column {x}");
        }
        // And filling it along one axis or the other.
        let rows: Vec<u32> = (0..h).filter(|&y| (0..w).any(|x| covered(x, y))).collect();
        let columns: Vec<u32> = (0..w).filter(|&x| (0..h).any(|y| covered(x, y))).collect();
        let span = |v: &[u32]| f64::from(v.last().unwrap() - v.first().unwrap() + 1);
        let (tall, wide) = (span(&rows) / f64::from(h), span(&columns) / f64::from(w));
        assert!(
            tall.max(wide) >= 0.8,
            "{name}: covers {tall:.2} of the height and {wide:.2} of the width"
        );
    }
}
