//! `shadelab render`: one scene file to one PNG.

use std::path::{Path, PathBuf};

use shadelab::{mesh, output};

use super::{with_renderer, DeviceArgs, Overrides};

#[derive(clap::Args)]
pub struct Args {
    /// The scene file (TOML; see the README's "Scenes").
    scene: PathBuf,
    /// The PNG to write [default: the scene's name with .png, in the current folder].
    #[arg(short, long, value_name = "OUT.png")]
    output: Option<PathBuf>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

/// `scenes/light-point.toml` renders to `light-point.png` here.
fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap_or(scene.as_os_str());
    let mut name = stem.to_os_string();
    name.push(".png");
    PathBuf::from(name)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.scene));
    output::check_png_path(&out, &[&args.scene])?;
    let scene = args.overrides.load(&args.scene)?;
    output::check_not_input(&out, &super::mesh_files(&scene))?;
    let meshes = mesh::build_all(&scene)?;
    args.overrides.explain_meshes(&scene, &meshes);
    let image = with_renderer(&args.device, |r| Ok(r.render(&scene, &meshes)?))?;
    let provenance = super::provenance(Some(&args.scene), scene.output.color_space);
    super::timed_write(&args.device, || {
        Ok(output::write_png_with(&out, &image, &provenance)?)
    })
}
