//! Colours as the user writes them.

use glam::DVec3;

/// Parses `R,G,B` (each 0..1) or `#rrggbb`.
pub fn parse(s: &str) -> Result<DVec3, String> {
    let s = s.trim();
    if let Some(hex) = s.strip_prefix('#') {
        if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err(format!("\"{s}\" is not a #rrggbb colour"));
        }
        let byte = |i: usize| f64::from(u8::from_str_radix(&hex[i..i + 2], 16).unwrap()) / 255.0;
        return Ok(DVec3::new(byte(0), byte(2), byte(4)));
    }
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("\"{p}\" is not a number"))
        })
        .collect::<Result<_, _>>()?;
    match parts.as_slice() {
        [r, g, b] if parts.iter().all(|c| (0.0..=1.0).contains(c)) => Ok(DVec3::new(*r, *g, *b)),
        [_, _, _] => Err(format!("\"{s}\": components must be in 0..1")),
        _ => Err(format!("\"{s}\": expected R,G,B or #rrggbb")),
    }
}
