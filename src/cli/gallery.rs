//! `shadelab gallery`: the lecture's materials as a labelled grid of lit
//! spheres, and optionally one PNG per cell.

use std::path::{Path, PathBuf};

use glam::DVec3;
use shadelab::gallery::{self, Axis};
use shadelab::scene::{LightType, OutputFormat, Shading, SpecularModel, MAX_IMAGE_SIDE};
use shadelab::{material_file, mesh, output, Error, RenderedImage};

use super::{parse_color, parse_vec3, with_renderer, DeviceArgs, Steps};

#[derive(clap::Args)]
pub struct Args {
    /// The PNG to write.
    #[arg(short, long, value_name = "OUT.png", default_value = "gallery.png")]
    output: PathBuf,
    /// Table names separated by commas, or a .toml or .mtl file of materials.
    #[arg(long, value_name = "LIST|FILE")]
    materials: Option<String>,
    /// How every sphere is shaded [default: phong].
    #[arg(long, value_enum)]
    shading: Option<Shading>,
    /// The specular term: Phong's (R.V)^n or Blinn's (N.H)^n [default: blinn-phong].
    #[arg(long, value_enum)]
    model: Option<SpecularModel>,
    /// The kind of the one light [default: point].
    #[arg(long, value_enum)]
    light: Option<LightType>,
    /// The light's position (directional: the direction towards it), as X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, default_value = "2,3,4", allow_hyphen_values = true)]
    light_position: DVec3,
    /// Cell size in pixels, 1..=16384 (the width is then the cells a row
    /// take, and a comparison's gutters).
    #[arg(long, value_name = "PIXELS", conflicts_with = "width", value_parser = clap::value_parser!(u32).range(1..=16384))]
    cell: Option<u32>,
    /// Image width in pixels [default: cells of 170 pixels (128 with
    /// --compare), as many a row as --columns and the materials give].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_IMAGE_SIDE)))]
    width: Option<u32>,
    /// Material blocks per row (1..=256) [default: 6, or fewer materials].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    columns: Option<u32>,
    /// Background colour (any colour form: R,G,B in 0..1, #rrggbb, a CSS name); the default
    /// dark grey shows black plastic and black rubber.
    #[arg(long, value_name = "COLOR", value_parser = parse_color, default_value = "0.25,0.25,0.25")]
    background: DVec3,
    /// Leave out the names, exponents and headings.
    #[arg(long)]
    no_labels: bool,
    /// Each material a block of its variants side by side (flat, Gouraud,
    /// Phong; ...), the blocks laid out as the grid, each variant named
    /// above its column.
    #[arg(long, value_enum)]
    compare: Option<Axis>,
    /// Colour depth of the image [default: rgba8].
    #[arg(long, value_enum)]
    format: Option<OutputFormat>,
    /// Ordered dithering before quantisation.
    #[arg(long)]
    dither: bool,
    /// Samples a pixel for anti-aliasing (multisampling): 1, 2, 4 or 8.
    #[arg(long, default_value_t = 4, value_parser = super::parse_samples)]
    samples: u32,
    /// Each sphere over a floor, with its shadow (seen from above and in front).
    #[arg(long)]
    shadows: bool,
    /// An equirectangular PNG every sphere reflects: by the mean of its
    /// specular colour, scaled by the square of its exponent over 76.8
    /// (chrome 0.77, gold 0.28, a plastic 0.09, a rubber 0.01: a rough
    /// material is no mirror).
    #[arg(long, value_name = "IMAGE.png")]
    environment: Option<PathBuf>,
    /// Also write one PNG per cell into this folder.
    #[arg(long, value_name = "DIR")]
    each: Option<PathBuf>,
    #[command(flatten)]
    device: DeviceArgs,
}

impl Args {
    /// An option `--compare` sets for every cell itself is an error, not
    /// silently ignored.
    fn check_compare(&self) -> anyhow::Result<()> {
        let given = match self.compare {
            Some(Axis::Shading) => self.shading.is_some().then_some("--shading"),
            Some(Axis::Model) => self.model.is_some().then_some("--model"),
            Some(Axis::Light) => self.light.is_some().then_some("--light"),
            Some(Axis::Depth) => self.format.is_some().then_some("--format"),
            None => None,
        };
        match given {
            Some(option) => Err(Error::Usage(format!(
                "{option} has no effect with --compare {}: the comparison sets it for every cell",
                self.compare.map_or("", Axis::name)
            ))
            .into()),
            None => Ok(()),
        }
    }

    fn options(&self) -> anyhow::Result<gallery::Options> {
        self.check_compare()?;
        let columns = self.columns.unwrap_or(6);
        let materials = match &self.materials {
            None => gallery::table_materials(),
            Some(m) if is_material_file(m) => {
                let (materials, warning) = material_file::load_warning(m.as_ref())?;
                if let Some(w) = warning {
                    super::warn(&w);
                }
                materials
            }
            Some(list) => gallery::named_materials(list)?,
        };
        let mut options = gallery::Options {
            materials,
            shading: self.shading.unwrap_or(Shading::Phong),
            model: self.model.unwrap_or(SpecularModel::BlinnPhong),
            light: self.light.unwrap_or(LightType::Point),
            light_position: self.light_position,
            width: 1024,
            columns,
            background: self.background,
            labels: !self.no_labels,
            compare: self.compare,
            format: self.format.unwrap_or(OutputFormat::Rgba8),
            dither: self.dither,
            samples: self.samples,
            shadows: self.shadows,
            environment: match &self.environment {
                Some(p) => Some(std::sync::Arc::new(
                    shadelab::scene::EnvironmentImage::read(p)?,
                )),
                None => None,
            },
            // A shading method asked for is shown on its mesh; else the
            // spheres are exact.
            ray_cast: self.shading.is_none() && self.compare != Some(Axis::Shading),
            ..gallery::Options::default()
        };
        // The width: as --width says, or what --cell's cells take, or cells
        // of the default size, as many a row as there are materials (and
        // variants): a gallery of two materials is two cells wide.
        let (width, why) = match (self.width, self.cell) {
            (Some(w), _) => (u64::from(w), None),
            (None, Some(c)) => (
                gallery::width_for_cell(&options, c),
                Some(format!("--cell {c}")),
            ),
            (None, None) => (
                gallery::default_width(&options),
                Some("the default cells".into()),
            ),
        };
        options.width = u32::try_from(width)
            .ok()
            .filter(|w| *w <= MAX_IMAGE_SIDE)
            .ok_or_else(|| {
                Error::Usage(format!(
                    "{}: {} cells a row make an image wider than {MAX_IMAGE_SIDE} pixels; \
                     give fewer --columns or a --width",
                    why.unwrap_or_default(),
                    gallery::cells_per_row(&options)
                ))
            })?;
        Ok(options)
    }
}

/// A `--materials` value naming a file (by its extension, in any case)
/// rather than a list of table names.
fn is_material_file(value: &str) -> bool {
    let ext = std::path::Path::new(value)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    matches!(ext.as_deref(), Some("toml" | "mtl"))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let material_file = args.materials.as_deref().filter(|m| is_material_file(m));
    let inputs: Vec<&Path> = material_file
        .map(Path::new)
        .into_iter()
        .chain(args.environment.as_deref())
        .collect();
    output::check_png_path(&args.output, &inputs)?;
    let options = args.options()?;
    if args.light_position.length() < 1e-12 {
        return Err(Error::Usage("--light-position must not be the origin".into()).into());
    }
    // Bad options are found before any device is needed.
    let layout = gallery::layout(&options)?;
    if let Some(dir) = &args.each {
        check_cell_names(&layout, dir, &args.output, &inputs)?;
    }
    let (image, singles) = with_renderer(&args.device, |renderer| {
        let (image, layout) = gallery::render(renderer, &options)?;
        let mut singles: Vec<(PathBuf, RenderedImage)> = Vec::new();
        if let Some(dir) = &args.each {
            let steps = Steps::new(layout.cells.len(), "cells");
            for cell in &layout.cells {
                let m = &options.materials[cell.index].1;
                steps.step(&gallery::cell_file_name(cell));
                let scene = gallery::cell_scene(&options, m, &cell.variant, layout.cell)?;
                let single = renderer.render(&scene, &mesh::build_all(&scene)?)?;
                singles.push((dir.join(gallery::cell_file_name(cell)), single));
            }
            steps.finish();
        }
        Ok((image, singles))
    })?;
    // All files or none: the folder is made and the images are written only
    // once every cell has rendered cleanly.
    if let Some(dir) = &args.each {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.clone(),
            source,
        })?;
    }
    // The gallery's scenes are built in, in the default (linear) colour space.
    let provenance = super::provenance(None, shadelab::scene::ColorSpace::Linear);
    super::timed_write(&args.device, || {
        let mut encoded = vec![(
            args.output.clone(),
            output::encode_png_with(&args.output, &image, &provenance)?,
        )];
        for (path, single) in &singles {
            encoded.push((
                path.clone(),
                output::encode_png_with(path, single, &provenance)?,
            ));
        }
        let files: Vec<(&Path, &[u8])> = encoded
            .iter()
            .map(|(p, b)| (p.as_path(), b.as_slice()))
            .collect();
        output::write_all_atomically(&files)?;
        Ok(())
    })
}

/// `--each DIR`: every cell needs a file name of its own (two materials of
/// one name would overwrite each other, or one the grid), and none may
/// replace an input.
fn check_cell_names(
    layout: &gallery::Layout,
    dir: &Path,
    grid: &Path,
    inputs: &[&Path],
) -> anyhow::Result<()> {
    if std::fs::metadata(dir).is_ok_and(|m| !m.is_dir()) {
        return Err(Error::Usage(format!(
            "--each {}: is a file, not a folder to write the cells in",
            dir.display()
        ))
        .into());
    }
    let mut seen = std::collections::HashMap::new();
    for (k, cell) in layout.cells.iter().enumerate() {
        let name = gallery::cell_file_name(cell);
        if let Some(first) = seen.insert(name.clone(), k) {
            return Err(Error::Usage(format!(
                "--each: cells {} and {} would both be written to {}; give the materials distinct names",
                first + 1,
                k + 1,
                dir.join(&name).display()
            ))
            .into());
        }
        let path = dir.join(&name);
        if output::same_destination(&path, grid) {
            return Err(Error::Usage(format!(
                "--each: cell {} would be written to {}, the grid's own output (-o)",
                k + 1,
                path.display()
            ))
            .into());
        }
        output::check_not_input(&path, inputs)?;
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
            return Err(Error::Usage(format!(
                "--each: cell {} would be written to {}, which is a folder",
                k + 1,
                path.display()
            ))
            .into());
        }
    }
    Ok(())
}
