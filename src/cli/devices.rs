//! `shadelab devices`: the Vulkan devices, the one chosen, and why any
//! cannot be used.

use shadelab::vk::{self, Validation};

#[derive(clap::Args)]
pub struct Args {
    #[arg(long)]
    validation: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let v = if args.validation {
        Validation::STANDARD
    } else {
        Validation::OFF
    };
    let instance = vk::Instance::new(v)?;
    let devices = vk::enumerate(&instance)?;
    let chosen = vk::choose(&devices, None).ok().map(|d| d.index);
    for d in &devices {
        let mark = if Some(d.index) == chosen { "*" } else { " " };
        println!(
            "{mark} {}: {} ({}, Vulkan {}, driver {})",
            d.index,
            d.name,
            d.kind_name(),
            vk::version_string(d.api_version),
            d.driver
        );
        for why in &d.unsuitable {
            println!("      unsuitable: {why}");
        }
    }
    if devices.is_empty() {
        println!("no Vulkan devices");
    }
    Ok(())
}
