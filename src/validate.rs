//! Validation-layer runs: every scene in every shading mode, rendered with
//! VK_LAYER_KHRONOS_validation on, each run's messages counted by kind. Each
//! scene gets its own instance and device, so messages from creating and
//! destroying them are attributed to that scene (destruction messages, such
//! as leak reports, in a row of their own).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::renderer::Timings;
use crate::scene::{Scene, Shading, Surface};
use crate::vk::{Message, Severity, Validation};
use crate::{mesh, Renderer, RendererOptions};

/// A message id that is counted as allowed rather than as a failure, with why.
pub struct Allowed {
    pub id_name: &'static str,
    pub reason: &'static str,
}

/// Message ids allowed in validation runs. Adding one needs its reason here and
/// in docs/validation.md.
pub const ALLOWED: &[Allowed] = &[Allowed {
    id_name: "UNASSIGNED-BestPractices-vkCreateInstance-specialuse-extension-debugging",
    reason: "best practices warns that VK_EXT_debug_utils and VK_EXT_validation_features are \
             debugging extensions; a validation run enables them on purpose (they carry the \
             messages and turn on synchronization validation), and a normal render does not",
}];

/// Why `m` is allowed, if it is.
pub fn allowed_reason(m: &Message) -> Option<&'static str> {
    ALLOWED
        .iter()
        .find(|a| a.id_name == m.id_name)
        .map(|a| a.reason)
}

/// One scene in one mode.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub scene: String,
    /// A shading mode, or "teardown" for messages from destroying the device and instance.
    pub mode: String,
    pub errors: usize,
    pub warnings: usize,
    pub performance_warnings: usize,
    pub allowed: usize,
    /// Wall time of the render (0 for teardown).
    pub ms: f64,
    pub messages: Vec<Message>,
    /// Why the scene could not be validated (bad input: it does not parse,
    /// a mesh file is bad, it exceeds a limit); the other scenes go on.
    pub error: Option<String>,
}

impl Row {
    /// The row of `messages` from one run of `scene` in `mode`.
    pub fn new(scene: &Path, mode: &str, ms: f64, messages: Vec<Message>) -> Row {
        let mut row = Row {
            scene: scene.display().to_string(),
            mode: mode.to_owned(),
            errors: 0,
            warnings: 0,
            performance_warnings: 0,
            allowed: 0,
            ms,
            messages,
            error: None,
        };
        for m in &row.messages {
            if allowed_reason(m).is_some() {
                row.allowed += 1;
            } else if m.severity == Severity::Error {
                row.errors += 1;
            } else if m.performance {
                row.performance_warnings += 1;
            } else if m.severity >= Severity::Warning {
                row.warnings += 1;
            }
        }
        row
    }

    /// A scene that could not be validated, and why.
    pub fn failed(scene: &Path, error: &dyn std::fmt::Display) -> Row {
        Row {
            error: Some(error.to_string()),
            ..Row::new(scene, "-", 0.0, Vec::new())
        }
    }

    /// True when nothing but allowed messages was seen (and the scene could
    /// be validated at all).
    pub fn clean(&self) -> bool {
        self.error.is_none() && self.errors + self.warnings + self.performance_warnings == 0
    }
}

/// The scene files named, with folders expanded to the `.toml` files in them, sorted.
pub fn scene_paths(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for arg in args {
        if arg.is_dir() {
            let entries = std::fs::read_dir(arg).map_err(|source| Error::Io {
                path: arg.clone(),
                source,
            })?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            found.sort();
            out.extend(found);
        } else {
            out.push(arg.clone());
        }
    }
    if out.is_empty() {
        return Err(Error::Usage("no scene files to validate".into()));
    }
    Ok(out)
}

/// Validates each scene in every shading mode, calling `on_row` as each row
/// is done. A scene that is bad input (it does not parse, a mesh file is
/// bad, it exceeds a limit) becomes a row with its error and the others go
/// on; a failure of Vulkan itself ends the run.
/// Validates every scene of `paths` in every mode; returns the rows and the
/// renderers' time split summed over the scenes.
pub fn run(
    paths: &[PathBuf],
    validation: Validation,
    device: Option<&str>,
    mut on_row: impl FnMut(&Row),
) -> Result<(Vec<Row>, Timings)> {
    let mut timings = Timings::default();
    let options = RendererOptions {
        validation: Validation {
            enabled: true,
            ..validation
        },
        device: device.map(str::to_owned),
        // Each run draws its scene once.
        resolve: crate::ResolveMethod::Subpass,
    };
    let mut rows = Vec::new();
    let mut push = |row: Row, rows: &mut Vec<Row>| {
        on_row(&row);
        rows.push(row);
    };
    for path in paths {
        let scene = Scene::load(path).and_then(|mut scene| {
            crate::quality::resolve(&mut scene)?;
            Ok(scene)
        });
        let scene = match scene {
            Ok(scene) => scene,
            Err(e) if e.is_input() => {
                push(Row::failed(path, &e), &mut rows);
                continue;
            }
            Err(e) => return Err(e),
        };
        let mut renderer = Renderer::new(&options)?;
        let log = renderer.log();
        // Every shading mode, then, where the scene ray-casts spheres, the
        // scene as written (the modes draw its spheres tessellated).
        let ray_cast = scene
            .objects
            .iter()
            .any(|o| o.surface == Surface::RayCast)
            .then(|| scene.clone());
        let modes = Shading::ALL
            .iter()
            .map(|&shading| {
                let mut s = scene.clone();
                s.set_shading(shading);
                (shading.name(), s)
            })
            .chain(ray_cast.map(|s| ("ray-cast", s)));
        for (mode, scene) in modes {
            let start = Instant::now();
            let rendered =
                mesh::build_all(&scene).and_then(|meshes| renderer.render(&scene, &meshes));
            match rendered {
                Ok(_) => {
                    let ms = start.elapsed().as_secs_f64() * 1e3;
                    push(Row::new(path, mode, ms, log.take()), &mut rows);
                }
                Err(e) if e.is_input() => {
                    push(Row::failed(path, &e), &mut rows);
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        timings.add(&renderer.timings());
        drop(renderer);
        let rest = log.take();
        if !rest.is_empty() {
            push(Row::new(path, "teardown", 0.0, rest), &mut rows);
        }
    }
    Ok((rows, timings))
}
