//! `shadelab gallery`: the lecture's materials as a labelled grid of lit
//! spheres, and optionally one PNG per cell.

use std::path::PathBuf;

use glam::DVec3;
use shadelab::gallery::{self, Axis};
use shadelab::scene::{LightType, OutputFormat, Shading, SpecularModel};
use shadelab::{material_file, mesh, output, Error, RenderedImage};

use super::{parse_color, parse_vec3, progress_bar, with_renderer, DeviceArgs};

#[derive(clap::Args)]
pub struct Args {
    #[arg(short, long, value_name = "OUT.png", default_value = "gallery.png")]
    output: PathBuf,
    /// Table names separated by commas, or a .toml or .mtl file of materials.
    #[arg(long, value_name = "LIST|FILE")]
    materials: Option<String>,
    #[arg(long, value_enum, default_value = "phong")]
    shading: Shading,
    #[arg(long, value_enum, default_value = "blinn-phong")]
    model: SpecularModel,
    #[arg(long, value_enum, default_value = "point")]
    light: LightType,
    /// The light's position (directional: the direction towards it), as X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, default_value = "2,3,4", allow_hyphen_values = true)]
    light_position: DVec3,
    /// Cell size in pixels (the width is then cell x columns).
    #[arg(long, value_name = "PIXELS", conflicts_with = "width")]
    cell: Option<u32>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1024)]
    width: u32,
    #[arg(long, default_value_t = 6)]
    columns: u32,
    /// Background color: R,G,B in 0..1 or #rrggbb.
    #[arg(long, value_name = "COLOR", value_parser = parse_color, default_value = "0,0,0")]
    background: DVec3,
    /// Leave out the names, exponents and headings.
    #[arg(long)]
    no_labels: bool,
    /// One row per material, one column per variant.
    #[arg(long, value_enum)]
    compare: Option<Axis>,
    /// Colour depth of the image.
    #[arg(long, value_enum, default_value = "rgba8")]
    format: OutputFormat,
    /// Ordered dithering before quantisation.
    #[arg(long)]
    dither: bool,
    /// Also write one PNG per cell into this folder.
    #[arg(long, value_name = "DIR")]
    each: Option<PathBuf>,
    #[command(flatten)]
    device: DeviceArgs,
}

impl Args {
    fn options(&self) -> anyhow::Result<gallery::Options> {
        let materials = match &self.materials {
            None => gallery::table_materials(),
            Some(m) if m.ends_with(".toml") || m.ends_with(".mtl") => {
                material_file::load(m.as_ref())?
            }
            Some(list) => gallery::named_materials(list)?,
        };
        let variant_count = match self.compare {
            Some(Axis::Model) => 2,
            Some(Axis::Depth) => 4,
            Some(_) => 3,
            None => self.columns,
        };
        Ok(gallery::Options {
            materials,
            shading: self.shading,
            model: self.model,
            light: self.light,
            light_position: self.light_position,
            width: self.cell.map_or(self.width, |c| c * variant_count),
            columns: self.columns,
            background: self.background,
            labels: !self.no_labels,
            compare: self.compare,
            format: self.format,
            dither: self.dither,
            ..gallery::Options::default()
        })
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    output::check_png_path(&args.output)?;
    let options = args.options()?;
    if args.light_position.length() < 1e-12 {
        return Err(Error::Usage("--light-position must not be the origin".into()).into());
    }
    // Bad options are found before any device is needed.
    gallery::layout(&options)?;
    let (image, singles) = with_renderer(&args.device, |renderer| {
        let (image, layout) = gallery::render(renderer, &options)?;
        let mut singles: Vec<(PathBuf, RenderedImage)> = Vec::new();
        if let Some(dir) = &args.each {
            std::fs::create_dir_all(dir).map_err(|source| Error::Io {
                path: dir.clone(),
                source,
            })?;
            let bar = progress_bar(layout.cells.len() as u64, "cells");
            for cell in &layout.cells {
                let m = &options.materials[cell.index].1;
                let scene = gallery::cell_scene(&options, m, &cell.variant, layout.cell)?;
                let single = renderer.render(&scene, &mesh::build_all(&scene)?)?;
                singles.push((dir.join(gallery::cell_file_name(cell)), single));
                bar.inc(1);
            }
            bar.finish_and_clear();
        }
        Ok((image, singles))
    })?;
    output::write_png(&args.output, &image)?;
    for (path, single) in &singles {
        output::write_png(path, single)?;
    }
    Ok(())
}
