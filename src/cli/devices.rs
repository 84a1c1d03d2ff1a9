//! `shadelab devices`: the Vulkan devices, the one chosen, and why any
//! cannot be used.

use shadelab::{version_string, Validation};

#[derive(clap::Args)]
pub struct Args {
    /// Enable the Khronos validation layer while listing.
    #[arg(long)]
    validation: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let v = if args.validation {
        Validation::STANDARD
    } else {
        Validation::OFF
    };
    let (devices, chosen) = shadelab::devices(v)?;
    for d in &devices {
        let mark = if Some(d.index) == chosen { "*" } else { " " };
        outln!(
            "{mark} {}: {} ({}, Vulkan {}, driver {})",
            d.index,
            d.name,
            d.kind_name(),
            version_string(d.api_version),
            d.driver
        )?;
        for why in &d.unsuitable {
            outln!("      unsuitable: {why}")?;
        }
    }
    if devices.is_empty() {
        outln!("no Vulkan devices")?;
    }
    Ok(())
}
