//! The material gallery: the lecture's "Example of Materials" slide as a
//! labelled grid of lit spheres, in table order. Every cell is the same
//! single-sphere scene (`cell_scene`) drawn into its own viewport, so the
//! whole grid is one render pass with one draw per sphere, each sphere's
//! material in its push constants; labels are drawn on the CPU afterwards.

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::material::{self, Material};
use crate::rendered::RenderedImage;
use crate::renderer::Renderer;
use crate::scene::{LightType, OutputFormat, Scene, Shading, SpecularModel};
use crate::{mesh, quantize, text};

/// What `--compare` puts side by side, one column per variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Axis {
    /// Flat | Gouraud | Phong shading.
    Shading,
    /// Phong | Blinn-Phong specular.
    Model,
    /// Directional | point | spot light.
    Light,
    /// Colour depths: rgba8 | rgb565 | rgb5a1 | rgba16.
    Depth,
}

impl Axis {
    pub fn name(self) -> &'static str {
        match self {
            Axis::Shading => "shading",
            Axis::Model => "model",
            Axis::Light => "light",
            Axis::Depth => "depth",
        }
    }
}

/// The default background: a dark grey, on which the table's darkest
/// materials (black plastic, black rubber) stand out, and light labels read.
pub const DEFAULT_BACKGROUND: DVec3 = DVec3::splat(0.25);

#[derive(Debug, Clone)]
pub struct Options {
    /// (label, material) in gallery order.
    pub materials: Vec<(String, Material)>,
    pub shading: Shading,
    pub model: SpecularModel,
    pub light: LightType,
    /// Where the light is (point, spot), or the direction towards it (directional).
    pub light_position: DVec3,
    /// Image width in pixels; each cell is width / columns wide.
    pub width: u32,
    pub columns: u32,
    pub background: DVec3,
    pub labels: bool,
    pub compare: Option<Axis>,
    pub segments: u32,
    pub format: OutputFormat,
    pub dither: bool,
    /// Samples a pixel (multisampled anti-aliasing): 4 by default.
    pub samples: u32,
    /// Each sphere rests over a floor and the light casts shadows, seen
    /// from above and in front (`gallery --shadows`).
    pub shadows: bool,
    /// `gallery --environment`: every material reflects this environment,
    /// by `gallery_reflect`: its specular colour, less as it is rougher.
    pub environment: Option<std::sync::Arc<crate::scene::EnvironmentImage>>,
    /// Phong cells draw exact spheres (`surface = "ray-cast"`), as
    /// `quality = "auto"` chooses for spheres of a cell's size: the default.
    /// The command line turns it off where a shading method is asked for
    /// (`--shading`, `--compare shading`), to show that method's mesh.
    pub ray_cast: bool,
}

impl Default for Options {
    /// The embedded default: the 24 materials, 6 x 4, 1024 pixels wide, labelled.
    fn default() -> Self {
        Options {
            materials: table_materials(),
            shading: Shading::Phong,
            model: SpecularModel::BlinnPhong,
            light: LightType::Point,
            light_position: DVec3::new(2.0, 3.0, 4.0),
            width: 1024,
            columns: 6,
            background: DEFAULT_BACKGROUND,
            labels: true,
            compare: None,
            segments: 64,
            format: OutputFormat::Rgba8,
            dither: false,
            samples: 4,
            shadows: false,
            environment: None,
            ray_cast: true,
        }
    }
}

/// The lecture's table, in its order.
pub fn table_materials() -> Vec<(String, Material)> {
    material::TABLE
        .iter()
        .map(|e| (e.name.to_owned(), e.material()))
        .collect()
}

/// Materials named in a comma-separated list (table names, as in scenes).
pub fn named_materials(list: &str) -> Result<Vec<(String, Material)>> {
    list.split(',')
        .map(str::trim)
        .filter(|n| !n.is_empty())
        .map(|name| match material::lookup(name) {
            Some(e) => Ok((e.name.to_owned(), e.material())),
            None => {
                let hint = material::nearest(name, material::TABLE.iter().map(|e| e.name))
                    .map(|n| format!("; did you mean \"{n}\"?"))
                    .unwrap_or_default();
                Err(Error::Usage(format!(
                    "--materials: unknown material \"{name}\"{hint} (`shadelab materials` lists them)"
                )))
            }
        })
        .collect::<Result<Vec<_>>>()
        .and_then(|m| {
            if m.is_empty() {
                Err(Error::Usage("--materials: no material named".into()))
            } else {
                Ok(m)
            }
        })
}

/// One column of a comparison (or the single column of a plain gallery).
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    pub heading: String,
    pub shading: Shading,
    pub model: SpecularModel,
    pub light: LightType,
    pub format: OutputFormat,
}

pub fn variants(o: &Options) -> Vec<Variant> {
    let base = Variant {
        heading: String::new(),
        shading: o.shading,
        model: o.model,
        light: o.light,
        format: o.format,
    };
    let with = |heading: &str, f: &dyn Fn(&mut Variant)| {
        let mut v = base.clone();
        v.heading = heading.to_owned();
        f(&mut v);
        v
    };
    match o.compare {
        None => vec![base.clone()],
        Some(Axis::Shading) => vec![
            with("flat", &|v| v.shading = Shading::Flat),
            with("Gouraud", &|v| v.shading = Shading::Gouraud),
            with("Phong", &|v| v.shading = Shading::Phong),
        ],
        Some(Axis::Model) => vec![
            with("Phong (R.V)^n", &|v| v.model = SpecularModel::Phong),
            with("Blinn-Phong (N.H)^n", &|v| {
                v.model = SpecularModel::BlinnPhong
            }),
        ],
        Some(Axis::Light) => vec![
            with("directional", &|v| v.light = LightType::Directional),
            with("point", &|v| v.light = LightType::Point),
            with("spot", &|v| v.light = LightType::Spot),
        ],
        Some(Axis::Depth) => OutputFormat::ALL
            .iter()
            .map(|&f| {
                // Two lines, so that each fits a cell.
                let heading = format!("{}\n{} bits", f.name(), f.bits().iter().sum::<u32>());
                with(&heading, &|v| v.format = f)
            })
            .collect(),
    }
}

fn toml_vec(v: DVec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// The single-sphere scene of one cell, `size` pixels square: what
/// `shadelab render` of that material gives, and what the gallery draws in
/// the cell's viewport.
pub fn cell_scene(o: &Options, m: &Material, v: &Variant, size: u32) -> Result<Scene> {
    // The cell's values come from the options and the materials (checked
    // where they are read), so an error here names the options.
    let mut scene = Scene::parse(
        Path::new("the gallery's options"),
        &cell_scene_text(o, m, v, size),
    )?;
    scene.environment_image = o.environment.clone();
    if o.shadows {
        let meshes = mesh::build_all(&scene)?;
        mesh::fit_camera(&mut scene, &meshes);
    }
    Ok(scene)
}

/// The share of the environment a material reflects in
/// `gallery --environment`: the mean of its specular colour, scaled by the
/// square of its exponent over 76.8 (the table's sharpest, chrome's),
/// capped at 1. A rough material blurs what it reflects, which a mirror
/// bounce cannot show, so it reflects less instead: chrome 0.77, gold
/// 0.28, a plastic 0.09, a rubber at most 0.012.
pub fn gallery_reflect(m: &Material) -> f64 {
    let gloss = (m.shininess / SHARPEST).clamp(0.0, 1.0).powi(2);
    (m.specular.x + m.specular.y + m.specular.z) / 3.0 * gloss
}

/// The table's sharpest exponent (0.6 x 128: emerald, ruby, chrome).
const SHARPEST: f64 = 76.8;

/// `cell_scene` as scene-file text.
pub fn cell_scene_text(o: &Options, m: &Material, v: &Variant, size: u32) -> String {
    let p = o.light_position;
    let light = match v.light {
        LightType::Directional => format!("type = \"directional\"\nto_light = {}", toml_vec(p)),
        LightType::Point => format!("type = \"point\"\nposition = {}", toml_vec(p)),
        LightType::Spot => format!(
            "type = \"spot\"\nposition = {}\ndirection = {}\ncutoff = 10.0\nexponent = 2.0",
            toml_vec(p),
            toml_vec(-p)
        ),
    };
    // With shadows: seen from above and in front, over a grey floor just
    // below the sphere, the light casting shadows.
    // The floor is large enough to hold the default light's shadow, and the
    // camera is fitted to it (`cell_scene`), so each cell shows its whole
    // floor with the background around it.
    let (camera, shadow, floor) = if o.shadows {
        (
            "eye = [0.0, 2.0, 4.0]\ntarget = [0.0, -0.2, 0.0]\nprojection = \"orthographic\"\nheight = 3.3",
            "shadow = true\n",
            "[[object]]\nmesh = \"plane\"\nscale = [2.5, 1.0, 2.2]\ntranslate = [-0.9, -1.0, -0.7]\n\
             material = { ambient = [0.3, 0.3, 0.3], diffuse = [0.6, 0.6, 0.6] }\n",
        )
    } else {
        ("projection = \"orthographic\"\nheight = 2.4", "", "")
    };
    format!(
        "[output]\nwidth = {size}\nheight = {size}\nbackground = {bg}\nformat = \"{format}\"\ndither = {dither}\nsamples = {samples}\n\
         [camera]\n{camera}\n\
         [lighting]\nshading = \"{shading}\"\nmodel = \"{model}\"\n{method}\
         [[light]]\n{light}\n{shadow}\
         [[object]]\n{surface}segments = {segments}\n\
         material = {{ ambient = {a}, diffuse = {d}, specular = {s}, emission = {e}, shininess = {n:?}, reflect = {r:?}, refract = {t:?}, ior = {i:?} }}\n{floor}",
        bg = toml_vec(o.background),
        format = v.format.name(),
        dither = o.dither,
        samples = o.samples,
        shading = v.shading.name(),
        model = v.model.name(),
        // Mapped: every cell's sphere lies at the one origin, each drawn in
        // its own viewport, and an exact ray test would find a cell's twins
        // there (a map's depth bias does not).
        method = if o.shadows {
            "shadow_method = \"map\"\n"
        } else {
            ""
        },
        segments = o.segments,
        surface = if o.ray_cast && v.shading == Shading::Phong {
            "surface = \"ray-cast\"\n"
        } else {
            ""
        },
        a = toml_vec(m.ambient),
        d = toml_vec(m.diffuse),
        s = toml_vec(m.specular),
        e = toml_vec(m.emission),
        n = m.shininess,
        r = if o.environment.is_some() {
            gallery_reflect(m).clamp(0.0, 1.0 - m.refract)
        } else {
            m.reflect
        },
        t = m.refract,
        i = m.ior,
    )
}

/// Where one cell's sphere and label are.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub material: String,
    /// Index into `Options::materials` (names may repeat in a material file).
    pub index: usize,
    pub variant: Variant,
    /// The sphere's viewport: x, y, width, height.
    pub viewport: [u32; 4],
}

pub struct Layout {
    pub width: u32,
    pub height: u32,
    pub cell: u32,
    pub label: u32,
    pub heading: u32,
    pub cells: Vec<Cell>,
    pub columns: Vec<Variant>,
}

impl Layout {
    /// The width of one material's block: its variants side by side (the
    /// cell width without `--compare`).
    pub fn block(&self) -> u32 {
        self.cell * self.columns.len() as u32
    }
}

/// Material blocks a row: `columns`, or as many as there are materials, so
/// that a gallery of a few materials has no empty columns. With --compare
/// each block holds the material's variants side by side; without, a
/// block is a cell.
pub fn blocks_per_row(o: &Options) -> u32 {
    o.columns.min(o.materials.len() as u32).max(1)
}

/// Cells a row: every block's variants.
pub fn cells_per_row(o: &Options) -> u32 {
    blocks_per_row(o) * variants(o).len() as u32
}

/// The space between two blocks of a comparison (none without one), for
/// cells of `cell` pixels.
fn gutter(o: &Options, cell: u32) -> u32 {
    if o.compare.is_some() {
        (cell / 6).max(8)
    } else {
        0
    }
}

/// The image width that gives cells of `cell` pixels, gutters included.
pub fn width_for_cell(o: &Options, cell: u32) -> u64 {
    let blocks = u64::from(blocks_per_row(o));
    u64::from(cell) * u64::from(cells_per_row(o)) + u64::from(gutter(o, cell)) * (blocks - 1)
}

/// The width of a gallery whose options give none: 1024 pixels for 6
/// cells a row (cells of 170), in proportion for fewer or more; a
/// comparison's cells 128 pixels, gutters aside.
pub fn default_width(o: &Options) -> u64 {
    if o.compare.is_some() {
        width_for_cell(o, 128)
    } else {
        1024 * u64::from(blocks_per_row(o)) / 6
    }
}

/// The lines of the comparison's headings (the most any variant's has).
fn heading_lines(variants: &[Variant]) -> u32 {
    variants
        .iter()
        .map(|v| v.heading.lines().count() as u32)
        .max()
        .unwrap_or(0)
}

/// The tallest grid the gallery lays out: the largest image lavapipe and
/// most GPUs draw (a device with a smaller limit refuses it when planned).
pub const MAX_GRID_SIDE: u32 = 16384;

pub fn layout(o: &Options) -> Result<Layout> {
    if o.materials.is_empty() {
        return Err(Error::Usage(
            "the gallery needs at least one material".into(),
        ));
    }
    if o.columns == 0 {
        return Err(Error::Usage("--columns must be at least 1".into()));
    }
    let variants = variants(o);
    let per_block = variants.len() as u32;
    let blocks = blocks_per_row(o);
    let rough = o.width / (blocks * per_block);
    let gutter = gutter(o, rough);
    let cell = o.width.saturating_sub(gutter * (blocks - 1)) / (blocks * per_block);
    if cell < 16 {
        return Err(Error::Usage(format!(
            "cells of {cell} pixels are too small: give a larger --width or --cell, or fewer --columns"
        )));
    }
    let block = cell * per_block;
    let label = if o.labels { (cell / 5).max(24) } else { 0 };
    // A heading line as tall as a label's name, and a little space.
    let heading = if o.labels && o.compare.is_some() {
        (label as f32 * (0.5 * heading_lines(&variants) as f32 + 0.3)) as u32
    } else {
        0
    };
    let margin = (o.width - block * blocks - gutter * (blocks - 1)) / 2;
    // The image's height is known from the counts: refused before a cell
    // is laid out.
    let rows = (o.materials.len() as u64).div_ceil(u64::from(blocks));
    let height = u64::from(heading) + rows * u64::from(cell + label);
    if height > u64::from(MAX_GRID_SIDE) {
        return Err(Error::Usage(format!(
            "{} materials in rows of {blocks} make an image {height} pixels tall, beyond \
             {MAX_GRID_SIDE}: give fewer materials, more --columns or a smaller --cell",
            o.materials.len()
        )));
    }
    let mut cells = Vec::new();
    for (index, (name, _)) in o.materials.iter().enumerate() {
        let (row, col) = (index as u32 / blocks, index as u32 % blocks);
        for (k, v) in variants.iter().enumerate() {
            cells.push(Cell {
                material: name.clone(),
                index,
                variant: v.clone(),
                viewport: [
                    margin + col * (block + gutter) + k as u32 * cell,
                    heading + row * (cell + label),
                    cell,
                    cell,
                ],
            });
        }
    }
    let rows = (o.materials.len() as u32).div_ceil(blocks);
    Ok(Layout {
        width: o.width,
        height: heading + rows * (cell + label),
        cell,
        label,
        heading,
        cells,
        columns: variants,
    })
}

/// The whole grid as one scene: every cell's sphere at the origin, in its own
/// viewport, lit by its variant's light alone.
pub fn gallery_scene(o: &Options, layout: &Layout) -> Result<Scene> {
    let mut scene: Option<Scene> = None;
    for cell in &layout.cells {
        let m = &o.materials[cell.index].1;
        let mut single = cell_scene(o, m, &cell.variant, layout.cell)?;
        let s = scene.get_or_insert_with(|| {
            let mut s = single.clone();
            s.objects.clear();
            s.lights.clear();
            s.output.width = layout.width;
            s.output.height = layout.height;
            // The grid's size comes from these options: errors about it name them.
            s.output.size_at =
                crate::error::FileLoc::file("gallery options (--width, --cell, --columns)");
            // The camera keeps the cell's square aspect: each viewport is a cell.
            s
        });
        let light = single.lights[0];
        let index = match s.lights.iter().position(|l| *l == light) {
            Some(i) => i,
            None => {
                s.lights.push(light);
                s.lights.len() - 1
            }
        };
        // The sphere (and with shadows its floor): every cell's objects lie
        // in the one world, each drawn in its cell's viewport only.
        for mut object in single.objects.drain(..) {
            object.viewport = Some(cell.viewport);
            object.lights = Some(index..index + 1);
            s.objects.push(object);
        }
    }
    let mut scene = scene.expect("at least one cell");
    if o.compare == Some(Axis::Depth) {
        // Formats differ per column, but a render pass has one target: render
        // 16 bits a channel, and quantise each cell to its format on the host.
        scene.output.format = OutputFormat::Rgba16;
        scene.output.dither = false;
    }
    Ok(scene)
}

/// Quantises each cell of a 16-bit gallery image to its variant's format, by
/// the rule the GPU path uses, and keeps the image 16 bits a channel, so the
/// rgba16 column shows all its bits (the other columns' levels are exact in
/// 16 bits too).
fn quantize_cells(image: &mut RenderedImage, layout: &Layout, dither: bool) {
    let Some(mut wide) = image.rgba16.take() else {
        return;
    };
    let width = image.width as usize;
    let covered = image.coverage().unwrap_or_default();
    for cell in &layout.cells {
        let [x0, y0, w, h] = cell.viewport.map(|v| v as usize);
        let format = cell.variant.format;
        let bits = format.bits();
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                let i = (y * width + x) * 4;
                let c = DVec3::new(
                    f64::from(wide[i]),
                    f64::from(wide[i + 1]),
                    f64::from(wide[i + 2]),
                ) / 65535.0;
                let covered = covered.get(y * width + x).copied().unwrap_or(false);
                let levels = quantize::quantize(c, x, y, format, dither && covered);
                for k in 0..3 {
                    image.rgba[i + k] = quantize::expand_to_8(levels[k], bits[k]);
                    wide[i + k] = quantize::expand_to_16(levels[k], bits[k]);
                }
            }
        }
    }
    image.rgba16 = Some(wide);
    image.format = OutputFormat::Rgba16;
}

fn exponent_label(n: f64) -> String {
    let s = format!("{n:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("n = {s}")
}

/// Renders the gallery: one frame, then the labels and headings.
pub fn render(renderer: &mut Renderer, o: &Options) -> Result<(RenderedImage, Layout)> {
    let layout = layout(o)?;
    let scene = gallery_scene(o, &layout)?;
    let meshes = mesh::build_all(&scene)?;
    let mut image = if o.compare == Some(Axis::Depth) {
        let mut image = renderer.render_with_depth(&scene, &meshes)?;
        quantize_cells(&mut image, &layout, o.dither);
        image
    } else {
        renderer.render(&scene, &meshes)?
    };
    if o.labels {
        let luminance = o.background.dot(DVec3::new(0.2126, 0.7152, 0.0722));
        let ink = if luminance > 0.5 {
            [20, 20, 20]
        } else {
            [225, 225, 225]
        };
        let label = layout.label as f32;
        let per_block = layout.columns.len();
        // Each material is labelled once, under its block; labels stay
        // inside it: shrunk, then abbreviated.
        for cell in layout.cells.iter().step_by(per_block) {
            let [x, y, _, h] = cell.viewport.map(|v| v as f32);
            let block = layout.block() as f32;
            let centre = x + block / 2.0;
            let m = &o.materials[cell.index].1;
            let room = block * 0.94;
            let (name, px) = text::fit(&cell.material, label * 0.42, room);
            text::draw_centred(&mut image, &name, centre, y + h, px, ink);
            let (exponent, px) = text::fit(&exponent_label(m.shininess), label * 0.36, room);
            text::draw_centred(&mut image, &exponent, centre, y + h + label * 0.5, px, ink);
        }
        // Each variant is named once, above its column of the first row.
        let first_row = layout
            .cells
            .iter()
            .filter(|c| c.viewport[1] == layout.heading);
        for cell in first_row.filter(|_| layout.heading > 0) {
            let x = cell.viewport[0] as f32 + layout.cell as f32 / 2.0;
            // One line under another, each as large as fits the cell.
            for (k, line) in cell.variant.heading.lines().enumerate() {
                let (line, px) = text::fit(line, label * 0.42, layout.cell as f32 * 0.94);
                let y = label * (0.15 + 0.5 * k as f32);
                text::draw_centred(&mut image, &line, x, y, px, ink);
            }
        }
    }
    Ok((image, layout))
}

/// A file name for a cell's own image: the material (and variant), spaces as dashes.
pub fn cell_file_name(cell: &Cell) -> String {
    let mut name = cell.material.replace([' ', '/', '\\'], "-");
    if !cell.variant.heading.is_empty() {
        let v: String = cell
            .variant
            .heading
            .chars()
            .take_while(|c| !c.is_whitespace())
            .collect();
        name = format!("{name}-{}", v.to_lowercase());
    }
    format!("{name}.png")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_layout_is_six_by_four_in_table_order() {
        let o = Options::default();
        let l = layout(&o).unwrap();
        assert_eq!(l.cells.len(), 24);
        assert_eq!((l.width, l.cell), (1024, 170));
        assert_eq!(l.cells[0].material, "emerald");
        assert_eq!(l.cells[5].viewport[1], 0, "first row");
        assert_eq!(l.cells[6].material, "brass");
        assert_eq!(
            l.cells[6].viewport[0], l.cells[0].viewport[0],
            "second row starts below the first"
        );
        assert_eq!(l.cells[23].material, "yellow rubber");
        assert_eq!(l.height, 4 * (170 + l.label));
    }

    #[test]
    fn comparisons_give_each_material_a_block_of_its_variants() {
        let o = Options {
            materials: named_materials("ruby, gold").unwrap(),
            compare: Some(Axis::Light),
            ..Options::default()
        };
        let l = layout(&o).unwrap();
        assert_eq!(l.cells.len(), 6);
        assert_eq!(l.cells[2].variant.light, LightType::Spot);
        assert_eq!(l.cells[3].material, "gold");
        let scene = gallery_scene(&o, &l).unwrap();
        assert_eq!(
            scene.lights.len(),
            3,
            "one light per variant, shared by the rows"
        );
        assert_eq!(scene.objects[4].lights, Some(1..2));
    }

    #[test]
    fn unknown_names_suggest_the_nearest() {
        let e = named_materials("ruby,emrald").unwrap_err().to_string();
        assert!(
            e.contains("unknown material \"emrald\"; did you mean \"emerald\"?"),
            "{e}"
        );
    }

    #[test]
    fn exponents_are_labelled_as_used() {
        assert_eq!(exponent_label(76.8), "n = 76.8");
        assert_eq!(exponent_label(0.21794872 * 128.0), "n = 27.897");
        assert_eq!(exponent_label(10.0), "n = 10");
    }
}
