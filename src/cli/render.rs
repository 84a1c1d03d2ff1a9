//! `shadelab render`: one scene file to one PNG.

use std::path::PathBuf;

use shadelab::{mesh, output};

use super::{with_renderer, DeviceArgs, Overrides};

#[derive(clap::Args)]
pub struct Args {
    scene: PathBuf,
    #[arg(short, long, value_name = "OUT.png")]
    output: PathBuf,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    output::check_png_path(&args.output, &[&args.scene])?;
    let scene = args.overrides.load(&args.scene)?;
    output::check_not_input(&args.output, &super::mesh_files(&scene))?;
    let meshes = mesh::build_all(&scene)?;
    args.overrides.explain_meshes(&scene, &meshes);
    let image = with_renderer(&args.device, |r| Ok(r.render(&scene, &meshes)?))?;
    super::timed_write(&args.device, || {
        Ok(output::write_png(&args.output, &image)?)
    })
}
