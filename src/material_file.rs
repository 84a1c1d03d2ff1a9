//! Lists of custom materials from a file, for the gallery: TOML (a table per
//! material, with the fields of a scene's `[materials.NAME]`) or MTL (read by
//! tobj: Ka, Kd, Ks, Ke and Ns of each `newmtl`; `illum 3` reflects by Ks's
//! mean, `d` below 1 (or `Tr` above 0) refracts the rest, `Ni` the index). Errors name the file, line
//! and column; materials keep the file's order.

use std::path::Path;

use glam::DVec3;
use indexmap::IndexMap;

use crate::error::{Error, FileLoc, Result};
use crate::material::Material;
use crate::scene::schema::RawMaterial;

/// Reads a `.toml` or `.mtl` file of materials, in file order.
pub fn load(path: &Path) -> Result<Vec<(String, Material)>> {
    load_warning(path).map(|(materials, _)| materials)
}

/// Named materials in file order.
pub type Materials = Vec<(String, Material)>;

/// `load`, and what a caller should warn of: an MTL file's keywords that
/// shadelab does not read (`map_Kd`, ...), as a scene's OBJ library warns.
pub fn load_warning(path: &Path) -> Result<(Materials, Option<String>)> {
    let is_mtl = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mtl"));
    if is_mtl {
        let mut mtl = load_mtl(path, AboveOne::Refuse)?;
        // Named materials are colours only: a texture map applies where
        // an OBJ file's own library gives it.
        if !mtl.textures.is_empty() {
            mtl.ignored
                .push("map_Kd (textures apply to an OBJ file's own materials)".into());
        }
        let warning = unused_warning(path, &mtl.ignored);
        return Ok((mtl.materials, warning));
    }
    Ok((load_any(path)?, None))
}

/// The warning for an MTL file's keywords that are not used (None: all are).
pub fn unused_warning(path: &Path, ignored: &[String]) -> Option<String> {
    (!ignored.is_empty()).then(|| {
        format!(
            "{}: not used by shadelab (it reads Ka, Kd, Ks, Ke, Ns, d, Tr, Ni, illum, map_Kd, map_Ka): {}",
            path.display(),
            ignored.join(", ")
        )
    })
}

fn load_any(path: &Path) -> Result<Vec<(String, Material)>> {
    let text = crate::input::read_text(path, "material", crate::input::MAX_MATERIAL_BYTES)?;
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("toml") => parse_toml(path, &text),
        Some("mtl") => Ok(load_mtl(path, AboveOne::Refuse)?.materials),
        _ => Err(Error::Usage(format!(
            "{}: a materials file must be .toml or .mtl",
            path.display()
        ))),
    }
}

fn parse_toml(path: &Path, text: &str) -> Result<Vec<(String, Material)>> {
    let table: IndexMap<String, toml::Spanned<RawMaterial>> =
        toml::from_str(text).map_err(|e| {
            let loc = match e.span() {
                Some(span) => FileLoc::at_offset(path, text, span.start),
                None => FileLoc::file(path),
            };
            Error::input(
                loc,
                e.message().trim().lines().collect::<Vec<_>>().join("; "),
            )
        })?;
    let mut out = Vec::new();
    for (name, m) in table {
        let span = m.span();
        let material = m.get_ref().resolve().map_err(|(at, message)| {
            // A default value has no span: point at the material's table.
            let at = if at.is_empty() { span.start } else { at.start };
            Error::input(FileLoc::at_offset(path, text, at), message)
        })?;
        out.push((name, material));
    }
    if out.is_empty() {
        return Err(Error::input(
            FileLoc::file(path),
            "no materials in the file",
        ));
    }
    Ok(out)
}

/// MTL colour statements (Ka, Kd, Ks, Ke) take three numbers or one (a
/// grey), Ns one. Returns the text tobj is to read (one-number colours
/// written out as three; the keywords shadelab does not read, and the
/// `spectral` and `xyz` colour forms, left out) and the keywords not used
/// (`map_Kd`, `Kd spectral`, ...), each once in order of first appearance. `d`, `Tr`,
/// `Ni` and `illum` give reflection and refraction (`parse_mtl`).
fn check_mtl(path: &Path, text: &str, above_one: AboveOne) -> Result<CheckedMtl> {
    let mut clamped: Vec<String> = Vec::new();
    let mut ignored: Vec<String> = Vec::new();
    let mut ignore = |what: String| {
        if !ignored.contains(&what) {
            ignored.push(what);
        }
    };
    let mut clean = String::with_capacity(text.len());
    let mut in_material = false;
    let mut optics = MtlOptics::default();
    let mut textures: Vec<(String, MapKind, MtlTexture)> = Vec::new();
    let mut current: Option<String> = None;
    for (n, line) in text.split_inclusive('\n').enumerate() {
        let body = line.split('#').next().unwrap_or("");
        let mut words = body.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        // A word's place from its own line (every `Ni`, and every colour
        // read as 1, keeps one: counting lines from the file's start for
        // each made a library of many materials quadratic).
        let at = |word: &str| {
            let column = line[..word.as_ptr() as usize - line.as_ptr() as usize]
                .chars()
                .count();
            FileLoc {
                file: path.to_owned(),
                line_col: Some((n + 1, column + 1)),
            }
        };
        let args: Vec<&str> = words.collect();
        if matches!(keyword, "d" | "Tr" | "Ni" | "illum") {
            // Reflection and refraction (`optics_key`): Tr, the
            // transparency, is written out as d = 1 - Tr for tobj.
            let v = optics_key(keyword, &args, in_material, &at)?;
            match keyword {
                "Tr" => {
                    clean.push_str(&format!("d {}\n", 1.0 - v));
                    optics.dissolve = Some(1.0 - v);
                }
                "d" => {
                    clean.push_str(&format!("d {v}\n"));
                    optics.dissolve = Some(v);
                }
                "Ni" => {
                    clean.push_str(&format!("Ni {v}\n"));
                    optics.ior = Some((v, at(keyword)));
                }
                _ => clean.push_str(&format!("illum {v}\n")),
            }
            continue;
        }
        if matches!(keyword, "map_Kd" | "map_Ka" | "map_Ks" | "map_Ke") && in_material {
            let name = current.clone().unwrap_or_default();
            let (texture, unread) = texture_statement(&args, at(keyword));
            for option in unread {
                ignore(format!("{keyword} {option}"));
            }
            if let Some(t) = texture {
                record_texture(&mut textures, name, keyword, t);
            }
            continue;
        }
        let colour = matches!(keyword, "Ka" | "Kd" | "Ks" | "Ke");
        if colour && matches!(args.first(), Some(&"spectral" | &"xyz")) {
            ignore(format!("{keyword} {}", args[0]));
            continue;
        }
        if !colour && !matches!(keyword, "newmtl" | "Ns") {
            // Not used, so not given to tobj either (a bare `map_Kd` is an
            // error there, and one without a location).
            ignore(keyword.to_string());
            continue;
        }
        // Above 1, a colour is refused or read as 1 (`AboveOne`).
        let over = |a: &&str| a.parse::<f64>().is_ok_and(|v| v > 1.0);
        if colour && above_one == AboveOne::Clamp && args.iter().any(over) {
            let first = args.iter().find(|a| over(a)).expect("one is over 1");
            clamped.push(format!("{}: {keyword} {first} read as 1", at(first)));
            let read: Vec<&str> = args.iter().map(|a| if over(a) { "1" } else { a }).collect();
            let read = if read.len() == 1 {
                vec![read[0]; 3]
            } else {
                read
            };
            clean.push_str(&format!("{keyword} {}\n", read.join(" ")));
        } else if colour && args.len() == 1 {
            clean.push_str(&format!("{keyword} {0} {0} {0}\n", args[0]));
        } else {
            clean.push_str(body.trim_end_matches(['\n', '\r']));
            clean.push('\n');
        }
        match keyword {
            "newmtl" => {
                if args.is_empty() {
                    return Err(Error::input(at(keyword), "newmtl needs a name"));
                }
                std::mem::take(&mut optics).check()?;
                in_material = true;
                current = Some(args.join(" "));
            }
            "Ka" | "Kd" | "Ks" | "Ke" | "Ns" => {
                if !in_material {
                    return Err(Error::input(
                        at(keyword),
                        format!("{keyword} before any newmtl"),
                    ));
                }
                check_numbers(keyword, &args, above_one, &at)?;
            }
            _ => unreachable!("only newmtl, the colours and Ns get here"),
        }
    }
    optics.check()?;
    Ok(CheckedMtl {
        clean,
        ignored,
        clamped,
        textures,
    })
}

/// A colour statement's numbers (three, or one grey) or `Ns`'s one: each
/// non-negative, finite in 32 bits and, for a colour, at most 1 where
/// `above_one` refuses more.
fn check_numbers(
    keyword: &str,
    args: &[&str],
    above_one: AboveOne,
    at: &dyn Fn(&str) -> FileLoc,
) -> Result<()> {
    let colour = keyword != "Ns";
    let ok = if keyword == "Ns" {
        args.len() == 1
    } else {
        args.len() == 1 || args.len() == 3
    };
    if !ok {
        return Err(Error::input(
            at(keyword),
            format!(
                "{keyword} takes {} number(s), found {}",
                if keyword == "Ns" { "1" } else { "3 (or 1)" },
                args.len()
            ),
        ));
    }
    for a in args {
        match a.parse::<f64>() {
            Ok(v) if colour && v > 1.0 && above_one == AboveOne::Refuse => {
                return Err(Error::input(
                    at(a),
                    format!("{keyword}: {a} is above 1 (colours are 0 to 1)"),
                ))
            }
            Ok(v) if v >= 0.0 && crate::scene::schema::fits_f32(v) => {}
            Ok(v) if v >= 0.0 => {
                return Err(Error::input(
                    at(a),
                    format!("{keyword}: {a} overflows the GPU's 32-bit floats"),
                ))
            }
            _ => {
                return Err(Error::input(
                    at(a),
                    format!("{keyword}: \"{a}\" is not a non-negative number"),
                ))
            }
        }
    }
    Ok(())
}

/// Material `name`'s texture from a `keyword` statement: the diffuse map
/// (`map_Kd`, or `map_Ka` where it has none), the specular (`map_Ks`) or
/// the emission map (`map_Ke`).
fn record_texture(
    textures: &mut Vec<(String, MapKind, MtlTexture)>,
    name: String,
    keyword: &str,
    t: MtlTexture,
) {
    let kind = match keyword {
        "map_Ks" => MapKind::Specular,
        "map_Ke" => MapKind::Emission,
        _ => MapKind::Diffuse,
    };
    match textures
        .iter()
        .position(|(n, k, _)| *n == name && *k == kind)
    {
        None => textures.push((name, kind, t)),
        Some(i) if keyword != "map_Ka" => textures[i].2 = t,
        Some(_) => {}
    }
}

/// Which term a texture map modulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MapKind {
    /// Ambient and diffuse.
    Diffuse,
    Specular,
    Emission,
}

/// A material's texture map statement (`map_Kd`), as read.
#[derive(Debug, Clone, PartialEq)]
pub struct MtlTexture {
    /// The image file, relative to the MTL file's folder.
    pub file: String,
    /// `-clamp on`: coordinates outside 0..1 read the edge.
    pub clamp: bool,
    /// Where the statement is.
    pub at: FileLoc,
}

/// `map_Kd [options] file`: the file (the words after the options) and
/// `-clamp`; the other options (scale, offset, bump multiplier, ...) are
/// returned, unread.
fn texture_statement(args: &[&str], at: FileLoc) -> (Option<MtlTexture>, Vec<String>) {
    let mut clamp = false;
    let mut unread: Vec<String> = Vec::new();
    let mut i = 0;
    while let Some(option) = args.get(i).filter(|a| a.starts_with('-')) {
        i += 1;
        // What follows each option: up to three numbers (-s, -o, -t), two
        // (-mm), or one word.
        let (least, most) = match *option {
            "-s" | "-o" | "-t" => (1, 3),
            "-mm" => (2, 2),
            _ => (1, 1),
        };
        let mut taken = 0;
        while taken < most && i + 1 < args.len() {
            let word = args[i];
            if taken >= least && word.parse::<f64>().is_err() {
                break;
            }
            if *option == "-clamp" {
                clamp = word == "on";
            }
            i += 1;
            taken += 1;
        }
        if *option != "-clamp" && !unread.iter().any(|u| u == option) {
            unread.push(option.to_string());
        }
    }
    let file = args[i.min(args.len())..].join(" ");
    let texture = (!file.is_empty()).then_some(MtlTexture { file, clamp, at });
    (texture, unread)
}

/// What `check_mtl` makes of an MTL file.
struct CheckedMtl {
    /// The text tobj is to read.
    clean: String,
    /// The keywords not used, each once.
    ignored: Vec<String>,
    /// Each colour read as 1, at its place (`AboveOne::Clamp`).
    clamped: Vec<String>,
    /// Each material's texture maps, by name and kind.
    textures: Vec<(String, MapKind, MtlTexture)>,
}

/// What an MTL colour above 1 (shadelab's colours are 0 to 1) gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AboveOne {
    /// An error at its place: a materials file given to the gallery.
    Refuse,
    /// Read as 1, with a warning: an OBJ file's library, as exporters
    /// write it (Blender writes Ke as the colour times its strength).
    Clamp,
}

/// One MTL material's `d` (or `Tr`) and `Ni`, checked together at its end.
#[derive(Default)]
struct MtlOptics {
    dissolve: Option<f64>,
    ior: Option<(f64, FileLoc)>,
}

impl MtlOptics {
    /// A material that refracts (d < 1) needs Ni within shadelab's range;
    /// one that does not has its Ni unused, whatever it is.
    fn check(self) -> Result<()> {
        let refracts = self.dissolve.is_some_and(|d| d < 1.0);
        match self.ior {
            Some((ior, at)) if refracts && !(1.0..=3.0).contains(&ior) => Err(Error::input(
                at,
                format!("Ni must be 1 to 3 for a material that refracts (d < 1), found {ior}"),
            )),
            _ => Ok(()),
        }
    }
}

/// `d` and `Tr` (0..1), `Ni` (a finite non-negative number) and `illum`
/// (an integer 0..10), each one number inside a material: its value.
fn optics_key(
    keyword: &str,
    args: &[&str],
    in_material: bool,
    at: &dyn Fn(&str) -> FileLoc,
) -> Result<f64> {
    if !in_material {
        return Err(Error::input(
            at(keyword),
            format!("{keyword} before any newmtl"),
        ));
    }
    let [a] = args else {
        return Err(Error::input(
            at(keyword),
            format!("{keyword} takes 1 number, found {}", args.len()),
        ));
    };
    let v = a.parse::<f64>().ok().filter(|v| v.is_finite());
    let ok = match keyword {
        "d" | "Tr" => v.filter(|v| (0.0..=1.0).contains(v)),
        "illum" => v.filter(|v| v.fract() == 0.0 && (0.0..=10.0).contains(v)),
        _ => v.filter(|v| *v >= 0.0),
    };
    ok.ok_or_else(|| {
        let rule = match keyword {
            "d" | "Tr" => "a number 0 to 1",
            "illum" => "an integer 0 to 10",
            _ => "a non-negative number",
        };
        Error::input(at(a), format!("{keyword}: \"{a}\" is not {rule}"))
    })
}

/// MTL text with CR-only and CR LF line ends as LF, as editors show them.
fn mtl_text(path: &Path) -> Result<String> {
    let text = crate::input::read_text(path, "material", crate::input::MAX_MATERIAL_BYTES)?;
    let text = crate::input::skip_bom(&text);
    Ok(text.replace("\r\n", "\n").replace('\r', "\n"))
}

/// An MTL file's materials in file order, and what a caller warns of.
pub struct Mtl {
    pub materials: Vec<(String, Material)>,
    /// The keywords it has that are not used, each once.
    pub ignored: Vec<String>,
    /// Each colour above 1 read as 1 (`AboveOne::Clamp`), at its place.
    pub clamped: Vec<String>,
    /// Each material's texture maps (`map_Kd`, else `map_Ka`; `map_Ks`,
    /// `map_Ke`), by name and kind.
    pub textures: Vec<(String, MapKind, MtlTexture)>,
}

/// Reads an MTL file (`Mtl`).
pub fn load_mtl(path: &Path, above_one: AboveOne) -> Result<Mtl> {
    let checked = check_mtl(path, &mtl_text(path)?, above_one)?;
    Ok(Mtl {
        materials: parse_mtl(path, &checked.clean)?,
        ignored: checked.ignored,
        clamped: checked.clamped,
        textures: checked.textures,
    })
}

/// Reads MTL text that `check_mtl` has passed.
fn parse_mtl(path: &Path, text: &str) -> Result<Vec<(String, Material)>> {
    let (materials, _) = tobj::load_mtl_buf(&mut std::io::BufReader::new(text.as_bytes()))
        .map_err(|e| Error::input(FileLoc::file(path), format!("cannot read MTL: {e}")))?;
    if materials.is_empty() {
        return Err(Error::input(
            FileLoc::file(path),
            "no materials (newmtl) in the file",
        ));
    }
    let rgb = |c: Option<[f32; 3]>, default: DVec3| {
        c.map_or(default, |c| {
            DVec3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]))
        })
    };
    let default = Material::default();
    Ok(materials
        .into_iter()
        .map(|m| {
            let specular = rgb(m.specular, default.specular);
            // d < 1 refracts the rest; illum 3 reflects by Ks's mean, within
            // what refraction leaves; Ni is the index (checked where it
            // matters, by `MtlOptics::check`).
            let refract = m
                .dissolve
                .map_or(0.0, |d| 1.0 - f64::from(d).clamp(0.0, 1.0));
            let reflect = if m.illumination_model == Some(3) {
                (specular.element_sum() / 3.0).clamp(0.0, 1.0 - refract)
            } else {
                0.0
            };
            let ior = m
                .optical_density
                .map(f64::from)
                .filter(|n| refract > 0.0 && (1.0..=3.0).contains(n))
                .unwrap_or(crate::material::DEFAULT_IOR);
            let material = Material {
                ambient: rgb(m.ambient, default.ambient),
                diffuse: rgb(m.diffuse, default.diffuse),
                specular,
                emission: rgb(m.emissive, DVec3::ZERO),
                // MTL's Ns is the specular exponent itself.
                shininess: m.shininess.map_or(default.shininess, f64::from),
                reflect,
                refract,
                ior,
            };
            (m.name, material)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::temp_file as write;

    #[test]
    fn mtl_materials_keep_order_and_fields() {
        let p = write(
            "two.mtl",
            "# two materials\nnewmtl shiny_red\nKa 0.1 0 0\nKd 0.8 0.1 0.1\nKs 1 1 1\nNs 96\n\nnewmtl glow\nKd 0.2 0.2 0.2\nKe 0.5 0.4 0.3\nillum 2\n",
        );
        let m = load(&p).unwrap();
        assert_eq!(
            m.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(),
            ["shiny_red", "glow"]
        );
        assert_eq!(m[0].1.shininess, 96.0);
        assert!((m[0].1.diffuse - DVec3::new(0.8, 0.1, 0.1)).length() < 1e-6);
        assert!((m[1].1.emission - DVec3::new(0.5, 0.4, 0.3)).length() < 1e-6);
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let p = write("bom.mtl", "\u{feff}newmtl a\nKd 0.5 0.5 0.5\n");
        let m = load(&p).unwrap();
        assert_eq!(m[0].0, "a");
        assert!((m[0].1.diffuse - DVec3::splat(0.5)).length() < 1e-6);
    }

    #[test]
    fn toml_materials_keep_order() {
        let p = write("m.toml", "[zinc]\ndiffuse = [0.5, 0.5, 0.5]\n[amber]\ndiffuse = [1.0, 0.7, 0.0]\nshininess = 20.0\n");
        let m = load(&p).unwrap();
        assert_eq!(m[0].0, "zinc");
        assert_eq!(m[1].1.shininess, 20.0);
    }

    #[test]
    fn malformed_files_name_file_line_and_column() {
        let p = write("bad.mtl", "newmtl a\nKd 0.5 0.5\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("bad.mtl:2:1: Kd takes 3 (or 1) number(s), found 2"),
            "{e}"
        );
        let p = write("bad2.mtl", "newmtl a\nKs 1 x 1\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("bad2.mtl:2:6: Ks: \"x\" is not a non-negative number"),
            "{e}"
        );
        // A key not used is read past, whatever follows it.
        let p = write("bare.mtl", "newmtl a\nKd 0.5\nmap_Kd\n");
        assert!((load(&p).unwrap()[0].1.diffuse - DVec3::splat(0.5)).length() < 1e-6);
        // Colours above 1 (a sweep found Ka 3e38 and Kd 5 read as given).
        let p = write("bad3.mtl", "newmtl a\nKd 0.5\nKa 0.1 3e38 0\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("bad3.mtl:3:8: Ka: 3e38 is above 1 (colours are 0 to 1)"),
            "{e}"
        );
        // An OBJ file's library reads them as 1, and says where.
        let mtl = load_mtl(&p, AboveOne::Clamp).unwrap();
        assert!((mtl.materials[0].1.ambient - DVec3::new(0.1, 1.0, 0.0)).length() < 1e-6);
        assert_eq!(mtl.clamped.len(), 1);
        assert!(
            mtl.clamped[0].ends_with("bad3.mtl:3:8: Ka 3e38 read as 1"),
            "{:?}",
            mtl.clamped
        );
        let p = write("glow.mtl", "newmtl a\nKe 2.5\n");
        let mtl = load_mtl(&p, AboveOne::Clamp).unwrap();
        assert_eq!(mtl.materials[0].1.emission, DVec3::ONE);
        let p = write("bad.toml", "[a]\ndiffuse = [1.0, 1.0]\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(e.contains("bad.toml:2:11:"), "{e}");
        let p = write("bad2.toml", "[a]\ndifuse = [1.0, 1.0, 1.0]\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(e.contains("bad2.toml:2:1: unknown field `difuse`"), "{e}");
    }
}
