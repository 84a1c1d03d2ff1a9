//! Colour depth and colour space on the GPU, validation on: 16-bit rgb565
//! and 15-bit rgb5a1 images hold only their levels and equal the 24-bit image
//! quantised; 16-bit channels reach the PNG; dithering lowers banding; sRGB
//! encoding matches the IEC curve at a hand-computed pixel; every format
//! matches the CPU reference.

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use shadelab::quantize::expand_to_8;
use shadelab::reference::raster;
use shadelab::scene::{ColorSpace, OutputFormat};
use shadelab::{mesh, RenderedImage, Scene};

/// A floor under a close point light: smooth gradients over the whole range.
const GRADIENT: &str = "[output]\nwidth = 160\nheight = 120\n\
    [camera]\neye = [0.0, 3.0, 3.0]\n\
    [lighting]\nshading = \"phong\"\nglobal_ambient = [0.0, 0.0, 0.0]\n\
    [[light]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\nattenuation = [0.3, 0.0, 0.4]\nspecular = [0.0, 0.0, 0.0]\n\
    [[object]]\nmesh = \"plane\"\nscale = [3.0, 1.0, 3.0]\nmaterial = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 0.8, 0.6] }\n";

fn scene(format: OutputFormat, dither: bool) -> Scene {
    let mut s = Scene::parse(Path::new("gradient.toml"), GRADIENT).unwrap();
    s.output.format = format;
    s.output.dither = dither;
    s
}

fn distinct(image: &RenderedImage, channel: usize) -> usize {
    image
        .rgba
        .chunks(4)
        .map(|p| p[channel])
        .collect::<BTreeSet<_>>()
        .len()
}

#[test]
fn rgb565_holds_its_levels_and_equals_rgba8_quantized() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let s8 = scene(OutputFormat::Rgba8, false);
    let meshes = mesh::build_all(&s8).unwrap();
    let full = r.render(&s8, &meshes).unwrap();
    for (format, bits) in [
        (OutputFormat::Rgb565, [5, 6, 5]),
        (OutputFormat::Rgb5a1, [5, 5, 5]),
    ] {
        let img = r.render(&scene(format, false), &meshes).unwrap();
        assert!(!img.quantized_on_host, "lavapipe renders {format:?} itself");
        let counts = [0, 1, 2].map(|c| distinct(&img, c));
        eprintln!(
            "{}: distinct R, G, B levels {counts:?} (24-bit: {:?})",
            format.name(),
            [0, 1, 2].map(|c| distinct(&full, c))
        );
        for c in 0..3 {
            assert!(
                counts[c] <= 1 << bits[c],
                "{format:?} channel {c}: {} levels",
                counts[c]
            );
            assert!(
                counts[c] > (1 << bits[c]) / 2,
                "the gradient spans the range"
            );
        }
        let mut worst = 0;
        for (p8, q) in full.rgba.chunks(4).zip(img.rgba.chunks(4)) {
            for c in 0..3 {
                let max = (1u32 << bits[c]) - 1;
                let expected = (f64::from(p8[c]) / 255.0 * f64::from(max)).round() as i64;
                let got = i64::from(q[c] >> (8 - bits[c]));
                worst = worst.max((expected - got).abs());
            }
        }
        assert!(
            worst <= 1,
            "{format:?}: {worst} levels from the quantised 24-bit image"
        );
    }
}

#[test]
fn rgba16_keeps_sixteen_bits_into_the_png() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let s = scene(OutputFormat::Rgba16, false);
    let img = r.render(&s, &mesh::build_all(&s).unwrap()).unwrap();
    let wide = img.rgba16.as_ref().expect("16-bit values");
    let levels: BTreeSet<u16> = wide.chunks(4).map(|p| p[0]).collect();
    assert!(
        levels.len() > 256,
        "more levels than 8 bits hold: {}",
        levels.len()
    );
    let dir = common::temp_dir("depth");
    let path = dir.join("wide.png");
    shadelab::output::write_png(&path, &img).unwrap();
    let back = image::open(&path).unwrap();
    assert_eq!(back.color(), image::ColorType::Rgb16);
    let back = back.to_rgb16();
    let (x, y) = (80, 70);
    let i = (y * 160 + x) as usize * 4;
    assert_eq!(back.get_pixel(x, y).0, [wide[i], wide[i + 1], wide[i + 2]]);
}

/// Banding: the error that survives an 8x8 box blur (a low pass as wide as
/// two dither tiles), against a 16-bit render, RMS over the blocks in 0..255
/// units. Quantisation leaves it as bands; dithering turns it into fine noise
/// that the blur removes.
fn banding(image: &RenderedImage, reference: &RenderedImage) -> f64 {
    let wide = reference.rgba16.as_ref().unwrap();
    let (w, h) = (image.width as usize, image.height as usize);
    let mut sum = 0.0;
    let mut n = 0;
    for by in 0..h / 8 {
        for bx in 0..w / 8 {
            let mut d = 0.0;
            for y in by * 8..by * 8 + 8 {
                for x in bx * 8..bx * 8 + 8 {
                    let i = (y * w + x) * 4;
                    d += f64::from(image.rgba[i]) / 255.0 - f64::from(wide[i]) / 65535.0;
                }
            }
            sum += (d / 64.0).powi(2);
            n += 1;
        }
    }
    (sum / n as f64).sqrt() * 255.0
}

/// A slow gradient: a wall lit from far to the left, about six 5-bit levels
/// across 256 pixels, so each band is some 40 pixels wide.
const SLOW: &str = "[output]\nwidth = 256\nheight = 64\n\
    [camera]\nprojection = \"orthographic\"\nheight = 2.0\n\
    [lighting]\nglobal_ambient = [0.0, 0.0, 0.0]\n\
    [[light]]\ntype = \"point\"\nposition = [-12.0, 0.0, 1.0]\ndiffuse = [3.0, 3.0, 3.0]\nspecular = [0.0, 0.0, 0.0]\n\
    [[object]]\nmesh = \"plane\"\nrotate = [90.0, 0.0, 0.0]\nscale = [5.0, 5.0, 5.0]\n\
    material = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 1.0, 1.0] }\n";

#[test]
fn dithering_lowers_banding() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let slow = |format, dither| {
        let mut s = Scene::parse(Path::new("slow.toml"), SLOW).unwrap();
        s.output.format = format;
        s.output.dither = dither;
        s
    };
    let s16 = slow(OutputFormat::Rgba16, false);
    let meshes = mesh::build_all(&s16).unwrap();
    let reference = r.render(&s16, &meshes).unwrap();
    for format in [OutputFormat::Rgb565, OutputFormat::Rgb5a1] {
        let plain = banding(
            &r.render(&slow(format, false), &meshes).unwrap(),
            &reference,
        );
        let dithered = banding(&r.render(&slow(format, true), &meshes).unwrap(), &reference);
        eprintln!("{}: banding (RMS of 8x8-blurred error, 0..255) {plain:.3} plain, {dithered:.3} dithered", format.name());
        assert!(
            dithered < plain * 0.5,
            "{format:?}: dithering should cut banding: {plain} -> {dithered}"
        );
    }
}

#[test]
fn srgb_encodes_the_lighting_result_by_the_iec_curve() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    // Lambert: N.L = 0.8 times diffuse 0.5 is 0.4 linear; sRGB-encoded 0.665 (170).
    let text = "[output]\nwidth = 65\nheight = 65\ncolor_space = \"srgb\"\n[camera]\nprojection = \"orthographic\"\n\
                [lighting]\nglobal_ambient = [0.0, 0.0, 0.0]\n\
                [[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\nspecular = [0.0, 0.0, 0.0]\n\
                [[object]]\nmesh = \"plane\"\nrotate = [90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\n\
                material = { ambient = [0.0, 0.0, 0.0], diffuse = [0.5, 0.5, 0.5] }\n";
    let img = r.render_text("srgb.toml", text);
    let encoded = 1.055 * 0.4f64.powf(1.0 / 2.4) - 0.055;
    common::assert_rgb(&img, 32, 32, [encoded; 3], 1.0);
    let legacy = r.render_text("linear.toml", &text.replace("color_space = \"srgb\"\n", ""));
    common::assert_rgb(&legacy, 32, 32, [0.4; 3], 1.0);
}

#[test]
fn every_format_matches_the_cpu_reference() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for format in OutputFormat::ALL {
        for dither in [false, true] {
            for space in [ColorSpace::Linear, ColorSpace::Srgb] {
                let mut s = scene(format, dither);
                s.output.color_space = space;
                let meshes = mesh::build_all(&s).unwrap();
                let gpu = r.render_with_depth(&s, &meshes).unwrap();
                let cpu = raster::render(&s, &meshes);
                // One level of the format: the widest step between adjacent
                // levels once expanded to 8 bits (9 for 5 bits, 1 for 8 and 16).
                let level = format
                    .bits()
                    .iter()
                    .map(|&b| {
                        let top = (1u32 << b.min(8)) - 1;
                        (1..=top)
                            .map(|l| expand_to_8(l, b.min(8)) - expand_to_8(l - 1, b.min(8)))
                            .max()
                            .unwrap()
                    })
                    .max()
                    .unwrap();
                let level = f64::from(level);
                let name = format!("{} dither {dither} {space:?}", format.name());
                common::assert_close(&name, &gpu, &cpu, level + 0.5, 0.001);
            }
        }
    }
}
