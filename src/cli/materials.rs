//! `shadelab materials`: the lecture's material table with the exponents used.

#[derive(clap::Args)]
pub struct Args {
    /// Print a JSON array: name, ambient, diffuse, specular, shininess (as in
    /// the table) and exponent (shininess x 128).
    #[arg(long)]
    json: bool,
}

/// One material as `--json` prints it, fields in the table's order.
#[derive(serde::Serialize)]
struct Row {
    name: &'static str,
    ambient: [f64; 3],
    diffuse: [f64; 3],
    specular: [f64; 3],
    shininess: f64,
    exponent: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let table = shadelab::material::TABLE;
    if args.json {
        let rows: Vec<Row> = table
            .iter()
            .map(|e| Row {
                name: e.name,
                ambient: e.ambient,
                diffuse: e.diffuse,
                specular: e.specular,
                shininess: e.table_shininess,
                exponent: e.exponent(),
            })
            .collect();
        outln!("{}", serde_json::to_string_pretty(&rows)?)?;
        return Ok(());
    }
    // Fixed decimals, so every column lines up (`--json` has every digit).
    outln!(
        "{:<16} {:<26} {:<26} {:<26} {:>9} {:>9}",
        "name",
        "ambient",
        "diffuse",
        "specular",
        "shininess",
        "exponent"
    )?;
    let rgb = |c: [f64; 3]| format!("{:.6} {:.6} {:.6}", c[0], c[1], c[2]);
    for e in table {
        outln!(
            "{:<16} {:<26} {:<26} {:<26} {:>9.6} {:>9.3}",
            e.name,
            rgb(e.ambient),
            rgb(e.diffuse),
            rgb(e.specular),
            e.table_shininess,
            e.exponent()
        )?;
    }
    Ok(())
}
