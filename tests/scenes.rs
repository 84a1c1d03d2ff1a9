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
