//! `shadelab color`: a colour converted between models.

use glam::DVec3;
use shadelab::{color, Error};

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ColorTo {
    Rgb,
    Hex,
    Hsv,
    Hsl,
    Cmyk,
    Xyz,
    All,
}

#[derive(clap::Args)]
pub struct Args {
    /// The colour: R,G,B (0..1), #rrggbb, #rgb, a CSS name, CSS's rgb(R,G,B)
    /// (0..255 or percentages), hsv(H,S,V), hsl(H,S,L) (S, V and L in 0..1
    /// or percentages) or cmyk(C,M,Y,K).
    #[arg(allow_hyphen_values = true)]
    color: String,
    /// The model to convert to, or all of them.
    #[arg(long, value_enum, default_value = "all")]
    to: ColorTo,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let rgb = color::parse(&args.color).map_err(Error::Usage)?;
    print_color(rgb, args.to, args.json)
}

/// Prints `rgb` in the requested models, components separated by spaces.
fn print_color(rgb: DVec3, to: ColorTo, json: bool) -> anyhow::Result<()> {
    let v3 = |v: DVec3| vec![v.x, v.y, v.z];
    let all: Vec<(&str, ColorTo, Option<Vec<f64>>)> = vec![
        ("rgb", ColorTo::Rgb, Some(v3(rgb))),
        ("hex", ColorTo::Hex, None),
        ("hsv", ColorTo::Hsv, Some(v3(color::rgb_to_hsv(rgb)))),
        ("hsl", ColorTo::Hsl, Some(v3(color::rgb_to_hsl(rgb)))),
        (
            "cmyk",
            ColorTo::Cmyk,
            Some(color::rgb_to_cmyk(rgb).to_vec()),
        ),
        // The input is sRGB-encoded, as colour pickers and hex codes are.
        (
            "xyz",
            ColorTo::Xyz,
            Some(v3(color::linear_srgb_to_xyz(color::srgb_to_linear(rgb)))),
        ),
    ];
    let wanted: Vec<_> = all
        .into_iter()
        .filter(|(_, k, _)| to == ColorTo::All || *k == to)
        .collect();
    if json {
        let mut out = serde_json::Map::new();
        for (name, _, values) in &wanted {
            let v = match values {
                Some(v) => serde_json::json!(v
                    .iter()
                    .map(|x| (x * 1e6).round() / 1e6)
                    .collect::<Vec<_>>()),
                None => serde_json::json!(color::to_hex(rgb)),
            };
            out.insert((*name).to_owned(), v);
        }
        outln!("{}", serde_json::Value::Object(out))?;
        return Ok(());
    }
    let number = |x: f64| {
        let s = format!("{:.6}", x + 0.0);
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    };
    for (name, _, values) in &wanted {
        let text = match values {
            Some(v) => v.iter().map(|x| number(*x)).collect::<Vec<_>>().join(" "),
            None => color::to_hex(rgb),
        };
        if to == ColorTo::All {
            outln!("{name:<5}{text}")?;
        } else {
            outln!("{text}")?;
        }
    }
    Ok(())
}
