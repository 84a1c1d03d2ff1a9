//! `shadelab materials`: the lecture's material table with the exponents used.

pub fn run() -> anyhow::Result<()> {
    outln!(
        "{:<16} {:>26} {:>26} {:>26} {:>10} {:>9}",
        "name",
        "ambient",
        "diffuse",
        "specular",
        "shininess",
        "exponent"
    )?;
    let rgb = |c: [f64; 3]| format!("{} {} {}", c[0], c[1], c[2]);
    for e in shadelab::material::TABLE {
        outln!(
            "{:<16} {:>26} {:>26} {:>26} {:>10} {:>9}",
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
