//! The viewer's scene: the file as loaded, the changes its keys make
//! (shading, specular model, samples, shadows, optics, materials), the
//! camera the mouse moves, and the frames drawn of them.
//!
//! A frame for a new camera moves the prepared frame (`Renderer::set_view`)
//! where the scene allows it, as `render --turntable` does; anything else
//! (a key, a reload, a new window size) plans and prepares the scene again.
//! Nothing replaces the last good frame but a frame drawn whole.

use std::path::{Path, PathBuf};

use shadelab::material::TABLE;
use shadelab::renderer::Prepared;
use shadelab::scene::camera::{Camera, Lens};
use shadelab::scene::{Shading, SpecularModel};
use shadelab::{mesh, output, RenderedImage, Renderer, Scene};

use super::super::watch::{self, Stamps};
use super::super::Overrides;

/// The changes the keys make to the scene as loaded.
#[derive(Debug, Clone, Default)]
struct Changes {
    shading: Option<Shading>,
    model: Option<SpecularModel>,
    samples: Option<u32>,
    no_shadows: bool,
    no_optics: bool,
    /// Objects given a material of the lecture's table: object, entry.
    materials: Vec<(usize, usize)>,
}

impl Changes {
    fn apply(&self, scene: &mut Scene) {
        if let Some(s) = self.shading {
            scene.set_shading(s);
        }
        if let Some(m) = self.model {
            scene.set_model(m);
        }
        if let Some(n) = self.samples {
            scene.output.samples = n;
        }
        if self.no_shadows {
            for l in &mut scene.lights {
                l.shadow = false;
            }
        }
        for &(object, entry) in &self.materials {
            if let Some(o) = scene.objects.get_mut(object) {
                o.material = TABLE[entry].material();
                o.file_materials = false;
            }
        }
        if self.no_optics {
            for o in &mut scene.objects {
                o.material.reflect = 0.0;
                o.material.refract = 0.0;
            }
        }
    }
}

/// The prepared frame, and the scene and meshes it was made from.
struct Frame {
    /// `None` where the scene's planar reflections follow the camera: each
    /// frame is then planned and drawn whole.
    prepared: Option<Prepared>,
    scene: Scene,
    meshes: Vec<mesh::Mesh>,
    size: (u32, u32),
}

pub struct Viewed {
    path: PathBuf,
    /// The scene as loaded, before the quality pass (which runs for each
    /// camera) and the keys' changes.
    base: Scene,
    /// The inputs' stamps from before the last good load.
    stamps: Stamps,
    changes: Changes,
    /// The changes of the last good frame: a change that cannot be drawn
    /// is taken back.
    good_changes: Changes,
    camera: Camera,
    frame: Option<Frame>,
    shown: Option<RenderedImage>,
    /// The scene must be planned again (a key, a reload).
    replan: bool,
    /// The camera moved since the last frame.
    moved: bool,
    /// Why the scene as it is on disk does not load (kept until it does).
    load_error: Option<String>,
    /// Why the last frame, key or screenshot failed (until a frame is drawn).
    error: Option<String>,
    /// The view's `render` options, for the command a screenshot prints:
    /// each option's name and words.
    render_options: Vec<(String, Vec<String>)>,
    reloads: u32,
    /// `reloads` when the frame was last prepared: fewer than `reloads`,
    /// the scene on disk is not yet what the frame shows.
    frame_reloads: u32,
}

impl Viewed {
    pub fn load(path: &Path, overrides: &Overrides) -> shadelab::Result<Viewed> {
        let stamps = watch::stamps(&[path.to_path_buf()]);
        let base = overrides.load_unresolved(path)?;
        // The quality pass once as `render` runs it: its warnings, its
        // errors before a window opens, and its choices with --explain.
        overrides.resolve(&mut base.clone())?;
        let stamps = fresh_stamps(&base, stamps);
        Ok(Viewed {
            path: path.to_path_buf(),
            camera: base.camera,
            base,
            stamps,
            changes: Changes::default(),
            good_changes: Changes::default(),
            frame: None,
            shown: None,
            replan: true,
            moved: false,
            load_error: None,
            error: None,
            render_options: render_options(),
            reloads: 0,
            frame_reloads: 0,
        })
    }

    /// The scene's `[output]` size: the window's first.
    pub fn output_size(&self) -> (u32, u32) {
        (self.base.output.width, self.base.output.height)
    }

    /// What the scene reads, to watch.
    pub fn inputs(&self) -> Vec<PathBuf> {
        mesh::inputs(&self.base)
    }

    /// The inputs' stamps from before they were read.
    pub fn stamps(&self) -> &Stamps {
        &self.stamps
    }

    /// What is wrong now: the scene on disk, else the last frame or key.
    pub fn error(&self) -> Option<&str> {
        self.load_error.as_deref().or(self.error.as_deref())
    }

    /// The scene as it is on disk does not load.
    pub fn load_failed(&self) -> bool {
        self.load_error.is_some()
    }

    /// The last good frame.
    pub fn shown(&self) -> Option<&RenderedImage> {
        self.shown.as_ref()
    }

    pub fn shown_size(&self) -> Option<(u32, u32)> {
        self.shown.as_ref().map(|i| (i.width, i.height))
    }

    /// Reads the scene again; a scene that does not load keeps the last
    /// good one, with the error shown.
    pub fn reload(&mut self, path: &Path, overrides: &Overrides) {
        let early = watch::stamps(&[path.to_path_buf()]);
        match overrides.load_unresolved(path) {
            Ok(scene) => {
                if scene.camera != self.base.camera {
                    self.camera = scene.camera;
                }
                self.stamps = fresh_stamps(&scene, early);
                self.base = scene;
                self.replan = true;
                self.load_error = None;
                self.error = None;
            }
            Err(e) => {
                // Not read again until it changes again.
                self.stamps = fresh_stamps(&self.base, early);
                let text = e.to_string();
                errln!("error: {}", super::super::one_line(&text));
                self.load_error = Some(text);
            }
        }
        self.reloads += 1;
    }

    /// How many times the scene was read again.
    pub fn reloads(&self) -> u32 {
        self.reloads
    }

    /// Shows a failure (title and stderr) until the next frame is drawn.
    pub fn set_error(&mut self, text: String) {
        errln!("error: {}", super::super::one_line(&text));
        self.error = Some(text);
    }

    /// The camera moved by `how` (from the current one).
    pub fn move_camera(&mut self, how: impl FnOnce(&Camera) -> Camera) {
        self.camera = how(&self.camera);
        self.moved = true;
    }

    /// The base scene with the keys' changes and the current camera, at
    /// `size`, through the quality pass for that camera.
    /// (`None`: at the scene's `[output]` size, as `render` draws it.)
    fn scene_at(&self, size: Option<(u32, u32)>) -> shadelab::Result<Scene> {
        let mut scene = self.base.clone();
        self.changes.apply(&mut scene);
        scene.camera = Camera {
            aspect: scene.camera.aspect,
            ..self.camera
        };
        if let Some((w, h)) = size {
            scene.set_size(Some(w), Some(h))?;
        }
        scene.warnings.clear();
        shadelab::quality::resolve(&mut scene)?;
        Ok(scene)
    }

    /// Draws a frame at `size` if anything changed; whether one was drawn.
    /// A failure is shown (title and stderr), the last good frame kept, and
    /// a camera that could not be drawn from is taken back.
    pub fn draw(&mut self, renderer: &mut Renderer, size: (u32, u32)) -> bool {
        let same_size = self.frame.as_ref().is_some_and(|f| f.size == size);
        if !(self.replan || self.moved || !same_size || self.shown.is_none()) {
            return false;
        }
        let preparing = self.replan || !same_size;
        let result = if preparing {
            self.prepare(renderer, size)
        } else {
            self.move_frame(renderer)
        };
        match result {
            Ok(image) => {
                self.shown = Some(image);
                self.replan = false;
                self.moved = false;
                if let Some(f) = &self.frame {
                    self.camera = f.scene.camera;
                }
                self.good_changes = self.changes.clone();
                if preparing {
                    self.frame_reloads = self.reloads;
                }
                self.error = None;
                true
            }
            Err(e) => {
                self.set_error(super::super::error_text(&e));
                self.moved = false;
                // Back to the camera of the last good frame.
                if let Some(f) = &self.frame {
                    self.camera = f.scene.camera;
                }
                if preparing && self.reloads != self.frame_reloads {
                    // The scene as reloaded cannot be drawn: every frame
                    // tries it again (a camera move does not go back to the
                    // old scene), until an edit mends it.
                    self.replan = true;
                } else {
                    // A key's change cannot be drawn: taken back, and the
                    // frame of the last good changes stays.
                    self.changes = self.good_changes.clone();
                    self.replan = false;
                }
                false
            }
        }
    }

    /// Plans and prepares the scene anew, and draws it.
    fn prepare(
        &mut self,
        renderer: &mut Renderer,
        size: (u32, u32),
    ) -> anyhow::Result<RenderedImage> {
        let scene = self.scene_at(Some(size))?;
        let meshes = mesh::build_all(&scene)?;
        let (prepared, image) = if shadelab::plan::follows_camera(&scene) {
            (None, renderer.render(&scene, &meshes)?)
        } else {
            let p = renderer.prepare_views(&scene, &meshes)?;
            let image = renderer.read(&p, false)?;
            (Some(p), image)
        };
        self.frame = Some(Frame {
            prepared,
            scene,
            meshes,
            size,
        });
        Ok(image)
    }

    /// Draws the prepared frame from the current camera.
    fn move_frame(&mut self, renderer: &mut Renderer) -> anyhow::Result<RenderedImage> {
        let frame = self.frame.as_mut().expect("a frame was prepared");
        let camera = Camera {
            aspect: frame.scene.camera.aspect,
            ..self.camera
        };
        let image = match frame.prepared.as_mut() {
            Some(p) => {
                let checked = p.plan().check_camera(&camera, "the view's camera")?;
                renderer.set_view(p, &checked)?;
                renderer.read(p, false)?
            }
            None => {
                let mut scene = frame.scene.clone();
                scene.camera = camera;
                renderer.render(&scene, &frame.meshes)?
            }
        };
        frame.scene.camera = camera;
        Ok(image)
    }

    /// What a key does to the scene or camera; whether anything changed.
    pub fn key(&mut self, key: &str) -> bool {
        let c = &mut self.changes;
        match key {
            "1" => c.shading = Some(Shading::Flat),
            "2" => c.shading = Some(Shading::Gouraud),
            "3" => c.shading = Some(Shading::Phong),
            "b" => {
                let now = c.model.unwrap_or_else(|| {
                    self.base
                        .objects
                        .first()
                        .map_or(SpecularModel::BlinnPhong, |o| o.model)
                });
                c.model = Some(match now {
                    SpecularModel::Phong => SpecularModel::BlinnPhong,
                    SpecularModel::BlinnPhong => SpecularModel::Phong,
                });
            }
            "m" => {
                let now = c.samples.unwrap_or(self.base.output.samples);
                c.samples = Some(match now {
                    1 => 2,
                    2 => 4,
                    4 => 8,
                    _ => 1,
                });
            }
            "h" => c.no_shadows = !c.no_shadows,
            "e" => c.no_optics = !c.no_optics,
            "f" => {
                self.fit();
                return true;
            }
            "r" => {
                self.camera = self.base.camera;
                self.moved = true;
                return true;
            }
            _ => return false,
        }
        if !super::super::quiet() {
            errln!("view: {}", self.describe());
        }
        self.replan = true;
        true
    }

    /// The keys' changes, in words.
    fn describe(&self) -> String {
        let c = &self.changes;
        let mut parts = Vec::new();
        if let Some(s) = c.shading {
            parts.push(format!("{} shading", s.name()));
        }
        if let Some(m) = c.model {
            parts.push(format!("{} specular", m.name()));
        }
        if let Some(n) = c.samples {
            parts.push(format!("{n} samples"));
        }
        if c.no_shadows {
            parts.push("shadows off".into());
        }
        if c.no_optics {
            parts.push("reflection and refraction off".into());
        }
        if parts.is_empty() {
            "the scene as it is".into()
        } else {
            parts.join(", ")
        }
    }

    /// The eye and target placed so the scene fills the view.
    fn fit(&mut self) {
        let Some(frame) = &self.frame else { return };
        let mut scene = frame.scene.clone();
        scene.camera = Camera {
            aspect: scene.camera.aspect,
            ..self.camera
        };
        let fit = shadelab::scene::View {
            fit: true,
            ..Default::default()
        };
        match scene.set_view(&fit) {
            Ok(()) => {
                self.camera = super::navigate::fit(&self.camera, &scene.camera);
                self.moved = true;
            }
            Err(e) => self.set_error(e.to_string()),
        }
    }

    /// Gives the object under `cursor` the next (`step` 1) or previous
    /// (-1) of the lecture's materials; whether there was one.
    pub fn next_material(&mut self, cursor: (f64, f64), step: isize) -> bool {
        let Some(frame) = &self.frame else {
            return false;
        };
        let Some(object) =
            shadelab::reference::object_at(&frame.scene, &frame.meshes, cursor.0, cursor.1)
        else {
            errln!("view: no object under the cursor");
            return false;
        };
        let m = &mut self.changes.materials;
        let entry = match m.iter_mut().find(|(o, _)| *o == object) {
            Some((_, e)) => {
                *e = (*e as isize + step).rem_euclid(TABLE.len() as isize) as usize;
                *e
            }
            None => {
                let e = if step > 0 { 0 } else { TABLE.len() - 1 };
                m.push((object, e));
                e
            }
        };
        errln!("view: object {object}: {}", TABLE[entry].name);
        self.replan = true;
        true
    }

    /// Prints the plan of the current frame, as `--explain` does.
    pub fn explain(&self, renderer: &Renderer) {
        let Some(frame) = &self.frame else { return };
        let explained = match &frame.prepared {
            Some(p) => p.plan().explain(&frame.meshes),
            None => match shadelab::plan::plan(&frame.scene, &frame.meshes, renderer.limits()) {
                Ok(plan) => plan.explain(&frame.meshes),
                Err(e) => {
                    errln!("plan: {e}");
                    return;
                }
            },
        };
        for line in explained.to_string().lines() {
            errln!("plan: {line}");
        }
    }

    /// Writes the current view into the current folder as the PNG `render`
    /// writes for its camera (the scene's `[output]` size), and prints the
    /// command that does.
    /// Returns the file written.
    pub fn screenshot(&mut self, renderer: &mut Renderer) -> anyhow::Result<PathBuf> {
        let scene = self.scene_at(None)?;
        let out = free_name(&self.path);
        output::check_png_path(&out, &[&self.path])?;
        super::super::check_not_an_input(&out, &scene)?;
        let meshes = mesh::build_all(&scene)?;
        let image = renderer.render(&scene, &meshes)?;
        let provenance = super::super::provenance(Some(&self.path), scene.output.color_space);
        output::write_png_with(&out, &image, &provenance)?;
        outln!("{}", self.render_command(&out))?;
        Ok(out)
    }

    /// The `render` command that writes the current view to `out`.
    fn render_command(&self, out: &Path) -> String {
        let v = |p: glam::DVec3| format!("{},{},{}", p.x, p.y, p.z);
        let c = &self.camera;
        let mut words = vec![
            "shadelab".to_owned(),
            "render".to_owned(),
            quote(&self.path.display().to_string()),
        ];
        let ch = &self.changes;
        // The view's own values replace the options it was given.
        let replaced = |name: &str| match name {
            "--shading" => ch.shading.is_some(),
            "--model" => ch.model.is_some(),
            "--samples" => ch.samples.is_some(),
            _ => false,
        };
        for (name, option) in &self.render_options {
            if !replaced(name) {
                words.extend(option.iter().cloned());
            }
        }
        words.extend([
            format!("--eye={}", v(c.eye)),
            format!("--target={}", v(c.target)),
            format!("--up={}", v(c.up)),
        ]);
        if let Lens::Perspective { fov_y } = c.lens {
            words.push(format!("--fov={fov_y}"));
        }
        if let Some(s) = ch.shading {
            words.push(format!("--shading={}", s.name().to_lowercase()));
        }
        if let Some(m) = ch.model {
            words.push(format!(
                "--model={}",
                m.name().to_lowercase().replace(' ', "-")
            ));
        }
        if let Some(n) = ch.samples {
            words.push(format!("--samples={n}"));
        }
        words.push(format!("-o {}", quote(&out.display().to_string())));
        let mut line = words.join(" ");
        let mut unsaid = Vec::new();
        if let (Lens::Orthographic { height }, Lens::Orthographic { height: was }) =
            (c.lens, self.base.camera.lens)
        {
            if height != was {
                unsaid.push(format!(
                    "the orthographic view height {height} ([camera] height)"
                ));
            }
        }
        if ch.no_shadows || ch.no_optics || !ch.materials.is_empty() {
            unsaid.push("the view's shadows, optics and materials".to_owned());
        }
        if !unsaid.is_empty() {
            line.push_str(&format!(
                "  # and {}, which render has no options for",
                unsaid.join(" and ")
            ));
        }
        line
    }
}

/// The stamps of what `scene` reads, the scene file's being `early` (from
/// before it was read), so an edit made while it was parsed is seen.
fn fresh_stamps(scene: &Scene, early: Stamps) -> Stamps {
    let inputs = mesh::inputs(scene);
    let mut stamps = watch::stamps(&inputs);
    if let (Some(i), Some(&first)) = (inputs.iter().position(|p| *p == scene.path), early.first()) {
        stamps[i] = first;
    }
    stamps
}

/// `SCENE-view-N.png` in the current folder, for the first N not taken.
fn free_name(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map_or_else(|| "view".into(), |s| s.to_string_lossy().into_owned());
    (1..)
        .map(|n| PathBuf::from(format!("{stem}-view-{n}.png")))
        .find(|p| !p.exists())
        .expect("a free name")
}

/// The options `view` was given that `render` takes too (the scene
/// overrides and device choice), each with its name, for the command a
/// screenshot prints. The scene is left out (the command gives it), and so
/// are the camera's options: the command gives the view's own.
fn render_options() -> Vec<(String, Vec<String>)> {
    let argv: Vec<String> = std::env::args().collect();
    let start = argv
        .iter()
        .position(|a| a == "view")
        .map_or(argv.len(), |i| i + 1);
    let left_out = [
        "--script",
        "--present-mode",
        "--validation",
        "--timings",
        "--eye",
        "--target",
        "--up",
        "--fov",
        "--azimuth",
        "--elevation",
        "--fit",
        "-q",
        "--quiet",
    ];
    let flags = [
        "--validation",
        "--timings",
        "--fit",
        "--dither",
        "--explain",
        "--headlight",
        "-q",
        "--quiet",
    ];
    let mut out = Vec::new();
    let mut words = argv[start..].iter();
    while let Some(w) = words.next() {
        let name = w.split('=').next().unwrap_or(w).to_owned();
        if !name.starts_with('-') {
            continue;
        }
        let takes_value = !flags.contains(&name.as_str()) && !w.contains('=');
        let mut option = vec![quote(w)];
        if takes_value {
            option.extend(words.next().map(|v| quote(v)));
        }
        if !left_out.contains(&name.as_str()) {
            out.push((name, option));
        }
    }
    out
}

/// A word for a shell: quoted where it holds anything but plain characters.
fn quote(word: &str) -> String {
    let plain = word
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "-_./,=+:@%".contains(c));
    if plain && !word.is_empty() {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}
