//! Colour models and spaces (the lecture's first half): RGB <-> HSV, HSL and
//! CMYK; sRGB's transfer curve (IEC 61966-2-1); linear sRGB <-> CIE XYZ (D65);
//! hex; and the colour syntaxes scenes and options accept.
//!
//! RGB, HSV, HSL and CMYK values are in 0..1, hue in degrees 0..360.

use glam::{DMat3, DVec3};

/// RGB -> (hue degrees, saturation, value) (Smith's hexcone).
pub fn rgb_to_hsv(c: DVec3) -> DVec3 {
    let (max, min) = (c.max_element(), c.min_element());
    let chroma = max - min;
    let s = if max > 0.0 { chroma / max } else { 0.0 };
    DVec3::new(hue(c, max, chroma), s, max)
}

pub fn hsv_to_rgb(hsv: DVec3) -> DVec3 {
    let (h, s, v) = (hsv.x, hsv.y, hsv.z);
    let chroma = v * s;
    from_hue(h, chroma) + DVec3::splat(v - chroma)
}

/// RGB -> (hue degrees, saturation, lightness).
pub fn rgb_to_hsl(c: DVec3) -> DVec3 {
    let (max, min) = (c.max_element(), c.min_element());
    let chroma = max - min;
    let l = (max + min) / 2.0;
    let s = if chroma == 0.0 {
        0.0
    } else {
        chroma / (1.0 - (2.0 * l - 1.0).abs())
    };
    DVec3::new(hue(c, max, chroma), s, l)
}

pub fn hsl_to_rgb(hsl: DVec3) -> DVec3 {
    let (h, s, l) = (hsl.x, hsl.y, hsl.z);
    let chroma = (1.0 - (2.0 * l - 1.0).abs()) * s;
    from_hue(h, chroma) + DVec3::splat(l - chroma / 2.0)
}

fn hue(c: DVec3, max: f64, chroma: f64) -> f64 {
    if chroma == 0.0 {
        return 0.0;
    }
    let h = if max == c.x {
        ((c.y - c.z) / chroma).rem_euclid(6.0)
    } else if max == c.y {
        (c.z - c.x) / chroma + 2.0
    } else {
        (c.x - c.y) / chroma + 4.0
    };
    h * 60.0
}

/// The RGB of a hue with the given chroma and zero minimum.
fn from_hue(h: f64, chroma: f64) -> DVec3 {
    let h = h.rem_euclid(360.0) / 60.0;
    let x = chroma * (1.0 - (h.rem_euclid(2.0) - 1.0).abs());
    match h as u32 {
        0 => DVec3::new(chroma, x, 0.0),
        1 => DVec3::new(x, chroma, 0.0),
        2 => DVec3::new(0.0, chroma, x),
        3 => DVec3::new(0.0, x, chroma),
        4 => DVec3::new(x, 0.0, chroma),
        _ => DVec3::new(chroma, 0.0, x),
    }
}

/// RGB -> CMYK, the subtractive model: K = 1 - max(R, G, B).
pub fn rgb_to_cmyk(c: DVec3) -> [f64; 4] {
    let k = 1.0 - c.max_element();
    if k >= 1.0 {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let cmy = (DVec3::ONE - c - DVec3::splat(k)) / (1.0 - k);
    [cmy.x, cmy.y, cmy.z, k]
}

pub fn cmyk_to_rgb([c, m, y, k]: [f64; 4]) -> DVec3 {
    (DVec3::ONE - DVec3::new(c, m, y)) * (1.0 - k)
}

/// The sRGB transfer function (IEC 61966-2-1): linear -> encoded, per channel.
pub fn srgb_encode(linear: f64) -> f64 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

pub fn srgb_decode(encoded: f64) -> f64 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

pub fn srgb_to_linear(c: DVec3) -> DVec3 {
    DVec3::new(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z))
}

pub fn linear_to_srgb(c: DVec3) -> DVec3 {
    DVec3::new(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z))
}

/// Linear sRGB -> CIE XYZ with the D65 white point (IEC 61966-2-1's matrix).
pub fn linear_srgb_to_xyz(c: DVec3) -> DVec3 {
    SRGB_TO_XYZ * c
}

pub fn xyz_to_linear_srgb(xyz: DVec3) -> DVec3 {
    SRGB_TO_XYZ.inverse() * xyz
}

/// Columns are the XYZ of the linear sRGB primaries red, green and blue.
const SRGB_TO_XYZ: DMat3 = DMat3::from_cols(
    DVec3::new(0.4124, 0.2126, 0.0193),
    DVec3::new(0.3576, 0.7152, 0.1192),
    DVec3::new(0.1805, 0.0722, 0.9505),
);

pub fn to_hex(c: DVec3) -> String {
    let b = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", b(c.x), b(c.y), b(c.z))
}

/// `#rrggbb` or its short form `#rgb` (each digit doubled, as CSS reads it).
pub fn parse_hex(s: &str) -> Result<DVec3, String> {
    let bad = || format!("\"{s}\" is not a #rrggbb or #rgb colour");
    let hex = s.strip_prefix('#').ok_or_else(bad)?;
    if !hex.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let digits: String = match hex.len() {
        6 => hex.to_owned(),
        3 => hex.chars().flat_map(|c| [c, c]).collect(),
        _ => return Err(bad()),
    };
    let byte = |i: usize| {
        f64::from(u8::from_str_radix(&digits[i..i + 2], 16).expect("checked hex digits")) / 255.0
    };
    Ok(DVec3::new(byte(0), byte(2), byte(4)))
}

/// A colour written as one string: `#rrggbb`, `#rgb`, or one of the 148 CSS
/// colour names (`tomato`, `rebeccapurple`; case ignored, and whitespace
/// around it, not within it), from the csscolorparser crate's table.
pub fn parse_string(s: &str) -> Result<DVec3, String> {
    let s = s.trim();
    if s.starts_with('#') {
        return parse_hex(s);
    }
    let key = s.to_ascii_lowercase();
    let named = (!key.contains(char::is_whitespace))
        .then(|| csscolorparser::NAMED_COLORS.get(key.as_str()))
        .flatten();
    let key: String = key.chars().filter(|c| !c.is_whitespace()).collect();
    match named {
        Some(rgb) => Ok(DVec3::from_array(rgb.map(|b| f64::from(b) / 255.0))),
        None => {
            let nearest = csscolorparser::NAMED_COLORS
                .keys()
                .min_by(|a, b| {
                    strsim::jaro_winkler(&key, b).total_cmp(&strsim::jaro_winkler(&key, a))
                })
                .filter(|n| strsim::jaro_winkler(&key, n) > 0.8);
            Err(match nearest {
                Some(n) => format!(
                    "\"{}\" is not a colour name; did you mean \"{n}\"?",
                    s.escape_debug()
                ),
                None => format!(
                    "\"{}\" is not a colour: give #rrggbb, #rgb or a CSS colour name",
                    s.escape_debug()
                ),
            })
        }
    }
}

/// A colour model a value can be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    Rgb,
    Hsv,
    Hsl,
    Cmyk,
}

/// Converts components in `model` to RGB, checking their ranges.
pub fn from_model(model: Model, v: &[f64]) -> Result<DVec3, String> {
    let (name, n) = match model {
        Model::Rgb => ("rgb", 3),
        Model::Hsv => ("hsv", 3),
        Model::Hsl => ("hsl", 3),
        Model::Cmyk => ("cmyk", 4),
    };
    if v.len() != n {
        return Err(format!("{name} takes {n} components, found {}", v.len()));
    }
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("{name} component {bad} is not finite"));
    }
    let unit = |x: &f64| (0.0..=1.0).contains(x);
    match model {
        Model::Hsv | Model::Hsl => {
            if !(0.0..=360.0).contains(&v[0]) {
                return Err(format!(
                    "{name} hue must be in 0..360 degrees, found {}",
                    v[0]
                ));
            }
            if !v[1..].iter().all(unit) {
                return Err(format!(
                    "{name} saturation and {} must be in 0..1",
                    if model == Model::Hsv {
                        "value"
                    } else {
                        "lightness"
                    }
                ));
            }
        }
        _ => {
            if !v.iter().all(unit) {
                return Err(format!("{name} components must be in 0..1"));
            }
        }
    }
    Ok(match model {
        Model::Rgb => DVec3::new(v[0], v[1], v[2]),
        Model::Hsv => hsv_to_rgb(DVec3::new(v[0], v[1], v[2])),
        Model::Hsl => hsl_to_rgb(DVec3::new(v[0], v[1], v[2])),
        Model::Cmyk => cmyk_to_rgb([v[0], v[1], v[2], v[3]]),
    })
}

/// Parses a colour option: `R,G,B` (0..1), `#rrggbb`, `#rgb`, a CSS colour name,
/// `hsv(H,S,V)`, `hsl(H,S,L)` or `cmyk(C,M,Y,K)`.
pub fn parse(s: &str) -> Result<DVec3, String> {
    let s = s.trim();
    if s.starts_with('#') || s.chars().next().is_some_and(char::is_alphabetic) && !s.contains('(') {
        return parse_string(s);
    }
    let Some((name, rest)) = s.split_once('(') else {
        // Bare components: R,G,B in 0..1.
        let v = components(s, s, Scale::Unit)?;
        return from_model(Model::Rgb, &v).map_err(|e| format!("\"{s}\": {e}"));
    };
    let body = rest
        .strip_suffix(')')
        .ok_or_else(|| format!("\"{s}\": missing ')'"))?;
    let (model, scale) = match name.trim().to_ascii_lowercase().as_str() {
        // CSS: numbers 0..255, or percentages.
        "rgb" => (Model::Rgb, Scale::Byte),
        "hsv" => (Model::Hsv, Scale::Unit),
        "hsl" => (Model::Hsl, Scale::Unit),
        "cmyk" => (Model::Cmyk, Scale::Unit),
        "rgba" | "hsla" => {
            return Err(format!(
                "\"{s}\": a colour here has no alpha; give {}(...) with three components",
                &name.trim()[..3]
            ))
        }
        other => {
            return Err(format!(
                "\"{s}\": unknown colour model \"{other}\" (rgb, hsv, hsl, cmyk)"
            ))
        }
    };
    let v = components(s, body, scale)?;
    if model != Model::Rgb {
        // A hue stays in degrees: "hsl(120, 100%, 50%)".
        if split(body).first().is_some_and(|h| h.ends_with('%')) {
            return Err(format!("\"{s}\": a hue is in degrees, not a percentage"));
        }
    }
    from_model(model, &v).map_err(|e| format!("\"{s}\": {e}"))
}

/// What a plain number means in a component: 0..1, or 0..255 (CSS's
/// `rgb()`). A percentage is a share of the whole either way.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Scale {
    Unit,
    Byte,
}

/// The components of `body`, split at commas or spaces as CSS writes them.
fn split(body: &str) -> Vec<&str> {
    let sep = if body.contains(',') { ',' } else { ' ' };
    body.split(sep)
        .map(str::trim)
        .filter(|p| !p.is_empty() || sep == ',')
        .collect()
}

/// `body`'s components as 0..1 values (`s` names the whole in messages).
fn components(s: &str, body: &str, scale: Scale) -> Result<Vec<f64>, String> {
    split(body)
        .into_iter()
        .map(|p| {
            let (number, percent) = match p.strip_suffix('%') {
                Some(n) => (n.trim(), true),
                None => (p, false),
            };
            let v = number
                .parse::<f64>()
                .map_err(|_| format!("\"{s}\": \"{p}\" is not a number"))?;
            let range = |lo: f64, hi: f64, unit: &str| {
                if v.is_finite() && (lo..=hi).contains(&v) {
                    Ok(())
                } else {
                    Err(format!("\"{s}\": \"{p}\" is outside {lo}..{hi}{unit}"))
                }
            };
            match (percent, scale) {
                (true, _) => range(0.0, 100.0, "%").map(|()| v / 100.0),
                (false, Scale::Byte) => range(0.0, 255.0, "").map(|()| v / 255.0),
                (false, Scale::Unit) => Ok(v),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// CSS's `rgb()`: numbers in 0..255 or percentages, commas or spaces;
    /// bare components stay 0..1; percentages in hsl() as CSS writes them.
    #[test]
    fn css_rgb_and_percentages() {
        let red = DVec3::new(1.0, 0.0, 0.0);
        for s in [
            "rgb(255,0,0)",
            "rgb(255, 0, 0)",
            "rgb(255 0 0)",
            "rgb(100%, 0%, 0%)",
            "1,0,0",
        ] {
            assert_eq!(parse(s), Ok(red), "{s}");
        }
        assert_eq!(parse("rgb(51, 102, 153)"), Ok(DVec3::new(0.2, 0.4, 0.6)));
        assert_eq!(parse("rgb(50%, 25%, 0%)"), Ok(DVec3::new(0.5, 0.25, 0.0)));
        let green = parse("hsl(120, 100%, 50%)").unwrap();
        assert!(close(green, DVec3::new(0.0, 1.0, 0.0), 1e-12), "{green}");
        assert_eq!(parse("hsl(120, 1, 0.5)"), Ok(green));
        for bad in [
            "rgb(256,0,0)",
            "rgb(101%,0%,0%)",
            "rgba(255,0,0,1)",
            "hsl(50%,1,1)",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).abs().max_element() <= tol
    }

    /// Published values: the HSV/HSL definitions' standard examples, and
    /// IEC 61966-2-1's primaries and white point.
    #[test]
    fn conversions_match_published_values() {
        let orange = DVec3::new(1.0, 0.5, 0.0);
        assert!(close(rgb_to_hsv(orange), DVec3::new(30.0, 1.0, 1.0), 1e-12));
        assert!(close(rgb_to_hsl(orange), DVec3::new(30.0, 1.0, 0.5), 1e-12));
        // Wikipedia's HSL/HSV table: #BFBF00 (0.75, 0.75, 0): H 60, S_V 1, V 0.75, S_L 1, L 0.375.
        let olive = DVec3::new(0.75, 0.75, 0.0);
        assert!(close(rgb_to_hsv(olive), DVec3::new(60.0, 1.0, 0.75), 1e-12));
        assert!(close(
            rgb_to_hsl(olive),
            DVec3::new(60.0, 1.0, 0.375),
            1e-12
        ));
        // The same table's blue-violet (0.255, 0.104, 0.918): H 251.1, S_V 0.887.
        let hsv = rgb_to_hsv(DVec3::new(0.255, 0.104, 0.918));
        assert!(
            (hsv.x - 251.1).abs() < 0.05 && (hsv.y - 0.887).abs() < 0.0005,
            "{hsv}"
        );
        assert_eq!(rgb_to_cmyk(DVec3::new(1.0, 0.0, 0.0)), [0.0, 1.0, 1.0, 0.0]);
        assert_eq!(rgb_to_cmyk(DVec3::ZERO), [0.0, 0.0, 0.0, 1.0]);
        let c = rgb_to_cmyk(DVec3::new(0.2, 0.4, 0.4));
        assert!((c[0] - 0.5).abs() < 1e-12 && c[1].abs() < 1e-12 && (c[3] - 0.6).abs() < 1e-12);
        // sRGB: 0.5 encoded is 0.2140 linear; 0.0031308 is the joint; 1 is 1.
        assert!((srgb_decode(0.5) - 0.214_041).abs() < 1e-6);
        assert!((srgb_encode(0.214_041_140_5) - 0.5).abs() < 1e-9);
        assert!((srgb_encode(0.003_130_8) - 0.040_45).abs() < 1e-6);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-15);
        // D65 white is XYZ (0.9505, 1.0000, 1.0890); red is (0.4124, 0.2126, 0.0193).
        assert!(close(
            linear_srgb_to_xyz(DVec3::ONE),
            DVec3::new(0.9505, 1.0, 1.089),
            1e-4
        ));
        assert!(close(
            linear_srgb_to_xyz(DVec3::X),
            DVec3::new(0.4124, 0.2126, 0.0193),
            1e-12
        ));
        assert_eq!(to_hex(DVec3::new(1.0, 0.5, 0.0)), "#ff8000");
        assert!(close(
            parse_hex("#FF8000").unwrap(),
            DVec3::new(1.0, 128.0 / 255.0, 0.0),
            1e-12
        ));
    }

    #[test]
    fn options_parse_every_syntax_and_reject_bad_ones() {
        assert_eq!(parse("0.5, 0, 1").unwrap(), DVec3::new(0.5, 0.0, 1.0));
        assert!(close(parse("hsv(120, 1, 1)").unwrap(), DVec3::Y, 1e-12));
        assert!(close(parse("hsl(240, 1, 0.5)").unwrap(), DVec3::Z, 1e-12));
        assert!(close(parse("cmyk(0, 1, 1, 0)").unwrap(), DVec3::X, 1e-12));
        assert!(close(parse("#00ff00").unwrap(), DVec3::Y, 1e-12));
        for (bad, why) in [
            ("1.5,0,0", "in 0..1"),
            ("1,0", "takes 3 components"),
            ("hsv(400, 1, 1)", "hue must be in 0..360"),
            ("cmyk(0, 0, 0)", "takes 4 components"),
            ("lab(1, 2, 3)", "unknown colour model"),
            ("#12g456", "#rrggbb"),
            ("1,x,0", "not a number"),
        ] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    proptest! {
        #[test]
        fn hsv_round_trips(r in 0.0..=1.0f64, g in 0.0..=1.0f64, b in 0.0..=1.0f64) {
            let c = DVec3::new(r, g, b);
            prop_assert!(close(hsv_to_rgb(rgb_to_hsv(c)), c, 1e-12));
        }

        #[test]
        fn hsl_round_trips(r in 0.0..=1.0f64, g in 0.0..=1.0f64, b in 0.0..=1.0f64) {
            let c = DVec3::new(r, g, b);
            prop_assert!(close(hsl_to_rgb(rgb_to_hsl(c)), c, 1e-12));
        }

        #[test]
        fn cmyk_round_trips_and_k_is_one_minus_max(r in 0.0..=1.0f64, g in 0.0..=1.0f64, b in 0.0..=1.0f64) {
            let c = DVec3::new(r, g, b);
            let cmyk = rgb_to_cmyk(c);
            prop_assert!((cmyk[3] - (1.0 - c.max_element())).abs() < 1e-15);
            prop_assert!(close(cmyk_to_rgb(cmyk), c, 1e-12));
        }

        #[test]
        fn srgb_and_xyz_round_trip(r in 0.0..=1.0f64, g in 0.0..=1.0f64, b in 0.0..=1.0f64) {
            let c = DVec3::new(r, g, b);
            prop_assert!(close(linear_to_srgb(srgb_to_linear(c)), c, 1e-12));
            prop_assert!(close(xyz_to_linear_srgb(linear_srgb_to_xyz(c)), c, 1e-12));
        }

        #[test]
        fn hex_round_trips_bytes(r in 0u8.., g in 0u8.., b in 0u8..) {
            let hex = format!("#{r:02x}{g:02x}{b:02x}");
            prop_assert_eq!(to_hex(parse_hex(&hex).unwrap()), hex);
        }
    }

    #[test]
    fn a_name_is_whole_whatever_its_case_and_the_whitespace_around_it() {
        let tomato = parse_string("tomato").unwrap();
        assert_eq!(parse_string(" TOMATO\n").unwrap(), tomato);
        for broken in ["to mato", "tom\tato", "tom\nato"] {
            let e = parse_string(broken).unwrap_err();
            assert!(e.contains("did you mean \"tomato\""), "{broken:?}: {e}");
        }
    }
}
