//! Texture maps and vertex colours: hand-computed texels and filters, each
//! colour space's treatment of an sRGB texture, the GPU against the f64
//! CPU reference (which samples the same mip levels), the texture
//! coordinates and colours of every mesh format, and bad or missing
//! textures.

mod common;

use std::path::{Path, PathBuf};

use shadelab::reference::raster;
use shadelab::{mesh, quality, Scene};

/// Writes an RGB PNG of `width` x `height` whose texel (x, y) is `texel(x, y)`.
fn png(path: &Path, width: u32, height: u32, texel: impl Fn(u32, u32) -> [u8; 3]) {
    let image = image::RgbImage::from_fn(width, height, |x, y| image::Rgb(texel(x, y)));
    image.save(path).unwrap();
}

/// The PNG bytes `png` would write.
fn png_bytes(width: u32, height: u32, texel: impl Fn(u32, u32) -> [u8; 3]) -> Vec<u8> {
    let image = image::RgbImage::from_fn(width, height, |x, y| image::Rgb(texel(x, y)));
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .unwrap();
    bytes
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A scene in `dir`, with its file materials split and its quality settled
/// as the commands do.
fn scene(dir: &Path, text: &str) -> Scene {
    let mut scene = Scene::parse(&dir.join("scene.toml"), text).unwrap_or_else(|e| panic!("{e}"));
    quality::resolve(&mut scene).unwrap();
    scene
}

/// Four distinct texels, 2 x 2: red, green / blue, white.
const QUAD: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];

/// Seen from above with -Z up, orthographically, unlit but for a global
/// ambient of 1 on an ambient-1 material: each pixel is its texel.
const TOP_DOWN: &str = "[output]\nwidth = 64\nheight = 64\nbackground = [0, 0, 0]\n\
    [camera]\nprojection = \"orthographic\"\nheight = 2\neye = [0, 3, 0]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\n\
    [lighting]\nglobal_ambient = [1, 1, 1]\n";

const UNLIT: &str = "material = { ambient = [1, 1, 1], diffuse = [0, 0, 0] }\n";

#[test]
fn a_nearest_plane_shows_each_texel_where_the_coordinates_put_it() {
    let dir = common::temp_dir("tex-nearest");
    png(&dir.join("quad.png"), 2, 2, |x, y| {
        QUAD[(y * 2 + x) as usize]
    });
    let text = format!(
        "{TOP_DOWN}[[object]]\nmesh = \"plane\"\ntexture = \"quad.png\"\ntexture_filter = \"nearest\"\n{UNLIT}"
    );
    let scene = scene(&dir, &text);
    let meshes = mesh::build_all(&scene).unwrap();
    // The plane's u runs along +X, its v along +Z (down the image here):
    // texel (0, 0) is the top-left quarter.
    let reference = raster::render(&scene, &meshes).image;
    for (x, y, texel) in [
        (8, 8, 0),
        (56, 8, 1),
        (8, 56, 2),
        (56, 56, 3),
        (31, 31, 0),
        (32, 32, 3),
    ] {
        common::assert_rgb(
            &reference,
            x,
            y,
            QUAD[texel].map(|c| f64::from(c) / 255.0),
            0.0,
        );
    }
    let Some(mut r) = common::renderer() else {
        return;
    };
    let gpu = r.render_scene(&scene);
    assert_eq!(gpu.rgba, reference.rgba, "every pixel is its texel on both");
}

#[test]
fn a_two_texel_gradient_filters_as_each_colour_space_says() {
    let dir = common::temp_dir("tex-gradient");
    png(&dir.join("bw.png"), 2, 1, |x, _| {
        if x == 0 {
            [0; 3]
        } else {
            [255; 3]
        }
    });
    let mut r = common::renderer();
    for space in ["linear", "srgb"] {
        let text = format!(
            "[output]\nwidth = 64\nheight = 4\nbackground = [0, 0, 0]\ncolor_space = \"{space}\"\n\
             [camera]\nprojection = \"orthographic\"\nheight = 0.125\neye = [0, 3, 0]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\n\
             [lighting]\nglobal_ambient = [1, 1, 1]\n\
             [[object]]\nmesh = \"plane\"\ntexture = \"bw.png\"\ntexture_wrap = \"clamp\"\n{UNLIT}"
        );
        let scene = scene(&dir, &text);
        let meshes = mesh::build_all(&scene).unwrap();
        let reference = raster::render(&scene, &meshes).image;
        let gpu = r.as_mut().map(|r| r.render_scene(&scene));
        for x in 0..64 {
            // u at the pixel's centre, in texels from the first texel's
            // centre: the weight of the white one, clamped at the edges.
            let u = (f64::from(x) + 0.5) / 64.0;
            let white = (u * 2.0 - 0.5).clamp(0.0, 1.0);
            // Linear: texels as stored, the output as is. sRGB: texels
            // decoded (0 and 1 stay), filtered, the result encoded.
            let expected = match space {
                "linear" => white,
                _ => shadelab::color::srgb_encode(white),
            };
            common::assert_rgb(&reference, x, 2, [expected; 3], 0.5);
            if let Some(gpu) = &gpu {
                common::assert_rgb(gpu, x, 2, [expected; 3], 1.0);
            }
        }
    }
}

/// A perspective view of a checker floor, sphere and box: every mip level
/// a distance selects, every shading, shadows and both colour spaces.
fn checker_scene(dir: &Path, shading: &str, light: &str, output: &str) -> Scene {
    png(&dir.join("checker.png"), 64, 64, |x, y| {
        if (x / 8 + y / 8) % 2 == 1 {
            [230, 60, 40]
        } else {
            [240, 240, 220]
        }
    });
    let text = format!(
        "[output]\nwidth = 160\nheight = 120\n{output}\n[camera]\neye = [0, 2.5, 5]\ntarget = [0, 0, 0]\n\
         [[light]]\ntype = \"point\"\nposition = [3, 5, 4]\n{light}\n\
         [[object]]\nmesh = \"plane\"\nscale = [3, 1, 3]\ntexture = \"checker.png\"\nmaterial = \"white plastic\"\nshading = \"{shading}\"\n\
         [[object]]\nmesh = \"sphere\"\ntranslate = [0, 1, 0]\ntexture = \"checker.png\"\nmaterial = \"white plastic\"\nshading = \"{shading}\"\n\
         [[object]]\nmesh = \"cube\"\ntranslate = [-2, 0.5, 1]\nscale = [0.5, 0.5, 0.5]\ntexture = \"checker.png\"\nshading = \"{shading}\"\n"
    );
    scene(dir, &text)
}

#[test]
fn textured_scenes_match_the_cpu_reference_in_every_shading() {
    let dir = common::temp_dir("tex-reference");
    let Some(mut r) = common::renderer() else {
        return;
    };
    // Measured here (lavapipe, 160 x 120): at most 2/255 anywhere. The
    // reference takes the level of detail from the coordinate's
    // differences across each 2 x 2 quad, as the GPU does; from each
    // pixel's own differences it was 4/255, on 0.2% of the pixels.
    for shading in ["flat", "gouraud", "phong"] {
        let scene = checker_scene(&dir, shading, "", "");
        let meshes = mesh::build_all(&scene).unwrap();
        let gpu = r.render_with_depth(&scene, &meshes).unwrap();
        let reference = raster::render(&scene, &meshes);
        let m = common::assert_close(&format!("checker {shading}"), &gpu, &reference, 2.0, 0.0);
        assert!(m.max_abs <= 2.0, "{shading}: {m}");
    }
    // Shadows on per-vertex draws carry the secondary colour's terms apart.
    // Their edges are where shadow maps and exact rays part, textured or
    // not: the shadowed scene's pixels beyond 2/255 are at most the
    // untextured shadowed scene's and the unshadowed textured one's together.
    for shading in ["flat", "gouraud"] {
        let mut over = Vec::new();
        for (light, textured) in [
            ("shadow = true", true),
            ("shadow = true", false),
            ("", true),
        ] {
            let mut scene = checker_scene(&dir, shading, light, "");
            if !textured {
                scene.objects.iter_mut().for_each(|o| o.texture = None);
            }
            let meshes = mesh::build_all(&scene).unwrap();
            let gpu = r.render_with_depth(&scene, &meshes).unwrap();
            let reference = raster::render(&scene, &meshes);
            let name = format!("checker {shading} {light} textured {textured}");
            let m = common::assert_close(&name, &gpu, &reference, 2.0, 0.01);
            over.push(m.frac_over * m.pixels_compared as f64);
        }
        assert!(
            over[0] <= over[1] + over[2],
            "{shading}: pixels over 2/255 {over:?}"
        );
    }
    // Decoding sRGB texels and encoding the result stretch the dark side
    // of the checker's edges: measured at most 4/255, beyond 2 on 0.29% of
    // the pixels (40 of 13,723).
    let scene = checker_scene(&dir, "phong", "", "color_space = \"srgb\"");
    let meshes = mesh::build_all(&scene).unwrap();
    let gpu = r.render_with_depth(&scene, &meshes).unwrap();
    let reference = raster::render(&scene, &meshes);
    let m = common::assert_close("checker srgb", &gpu, &reference, 2.0, 0.003);
    assert!(m.max_abs <= 4.0, "srgb: {m}");
}

/// `anisotropy` reaches the sampler: a floor at a grazing angle changes
/// where it recedes (lavapipe filters anisotropically), under validation.
#[test]
fn anisotropic_filtering_changes_the_receding_floor() {
    let dir = common::temp_dir("tex-aniso");
    png(&dir.join("checker.png"), 64, 64, |x, y| {
        if (x / 4 + y / 4) % 2 == 1 {
            [0; 3]
        } else {
            [255; 3]
        }
    });
    let Some(mut r) = common::renderer() else {
        return;
    };
    // Unlit but for the global ambient; the horizon is near row 27.
    let mut image = |anisotropy: u32| {
        let text = format!(
            "[output]\nwidth = 128\nheight = 64\n[camera]\neye = [0, 0.3, 3]\ntarget = [0, 0, 0]\n\
             [lighting]\nglobal_ambient = [1, 1, 1]\nanisotropy = {anisotropy}\n\
             [[object]]\nmesh = \"plane\"\nscale = [4, 1, 4]\ntexture = \"checker.png\"\n{UNLIT}"
        );
        r.render_scene(&scene(&dir, &text))
    };
    let (plain, sharp) = (image(1), image(16));
    let differ = |rows: std::ops::Range<u32>| {
        rows.flat_map(|y| (0..128).map(move |x| (x, y)))
            .filter(|&(x, y)| plain.pixel(x, y)[..3] != sharp.pixel(x, y)[..3])
            .count()
    };
    // Above the horizon nothing is drawn; below it (minified, at a grazing
    // angle) the two filters part.
    assert_eq!(differ(0..26), 0);
    assert!(differ(28..40) > 100, "{} far pixels differ", differ(28..40));
}

#[test]
fn a_textured_sphere_has_no_crease_at_its_seam() {
    let dir = common::temp_dir("tex-seam");
    png(&dir.join("white.png"), 4, 4, |_, _| [255; 3]);
    let plain = scene(&dir, "[[object]]\nmesh = \"sphere\"\nsegments = 24\n");
    let textured = scene(
        &dir,
        "[[object]]\nmesh = \"sphere\"\nsegments = 24\ntexture = \"white.png\"\n",
    );
    let (a, b) = (
        mesh::build_all(&plain).unwrap(),
        mesh::build_all(&textured).unwrap(),
    );
    assert_eq!(a[0].triangle_count(), b[0].triangle_count());
    // The seam's and the poles' vertices are doubled, and get the normals
    // the shared vertices have: each position's one normal.
    for (p, n) in b[0].positions.iter().zip(&b[0].normals) {
        let i = a[0]
            .positions
            .iter()
            .position(|q| (*q - *p).length() < 1e-12)
            .unwrap();
        assert!(
            (a[0].normals[i] - *n).length() < 1e-12,
            "at {p}: {n} against {}",
            a[0].normals[i]
        );
    }
}

#[test]
fn vertex_colours_replace_ambient_and_diffuse_in_every_format() {
    let dir = common::temp_dir("tex-colours");
    // One quad, corners red, green, blue, white, in the plane y = 0 facing +Y.
    let corners = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ];
    let colours: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
    let mut obj = String::new();
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\n\
         property list uchar int vertex_indices\nend_header\n",
    );
    for (p, c) in corners.iter().zip(&colours) {
        let f = c.map(|v| f64::from(v) / 255.0);
        obj.push_str(&format!(
            "v {} {} {} {} {} {}\n",
            p[0], p[1], p[2], f[0], f[1], f[2]
        ));
        ply.push_str(&format!(
            "{} {} {} {} {} {}\n",
            p[0], p[1], p[2], c[0], c[1], c[2]
        ));
    }
    // Counter-clockwise seen from +Y: 0, 3, 2, 1.
    obj.push_str("f 1 4 3 2\n");
    ply.push_str("4 0 3 2 1\n");
    write(&dir, "quad.obj", obj);
    write(&dir, "quad.ply", ply);
    let mut r = common::renderer();
    for file in ["quad.obj", "quad.ply"] {
        for (key, shading) in [
            ("", "gouraud"),
            ("", "phong"),
            ("vertex_colors = false\n", "gouraud"),
        ] {
            let text = format!(
                "{TOP_DOWN}[[object]]\nmesh = \"{file}\"\nshading = \"{shading}\"\n{key}\
                 material = {{ ambient = [0.5, 0.5, 0.5], diffuse = [0, 0, 0] }}\n"
            );
            let scene = scene(&dir, &text);
            let meshes = mesh::build_all(&scene).unwrap();
            let reference = raster::render(&scene, &meshes).image;
            // Near each corner, its colour (times the ambient 1 x 1 the
            // colour replaces); off, the material's 0.5 grey everywhere.
            for (k, (x, y)) in [(1, 1), (62, 1), (62, 62), (1, 62)].into_iter().enumerate() {
                let expected = if key.is_empty() {
                    colours[k].map(|v| f64::from(v) / 255.0)
                } else {
                    [0.5; 3]
                };
                common::assert_rgb(&reference, x, y, expected, 12.0);
            }
            if let Some(r) = r.as_mut() {
                let gpu = r.render_with_depth(&scene, &meshes).unwrap();
                let full = raster::render(&scene, &meshes);
                common::assert_close(&format!("{file} {shading} {key}"), &gpu, &full, 1.0, 0.0);
            }
        }
    }
}

#[test]
fn obj_colours_on_some_vertices_only_leave_the_others_white() {
    let dir = common::temp_dir("tex-some-colours");
    write(
        &dir,
        "p.obj",
        "v 0 0 0 1 0 0\nv 2 0 0 2\nv 0 1 0 0 0 1\nf 1 2 3\n",
    );
    let s = scene(&dir, "[[object]]\nmesh = \"p.obj\"\nweld = false\n");
    let m = &mesh::build_all(&s).unwrap()[0];
    let corners: Vec<(glam::DVec3, glam::DVec3)> = m
        .indices
        .iter()
        .map(|&i| (m.positions[i as usize], m.colors[i as usize]))
        .collect();
    // The second vertex: white, at (2, 0, 0) / w = (1, 0, 0).
    let expected = [
        ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([1.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
    ];
    for ((p, c), (ep, ec)) in corners.iter().zip(expected) {
        assert_eq!((p.to_array(), c.to_array()), (ep, ec), "{corners:?}");
    }
}

#[test]
fn obj_map_kd_and_gltf_base_colour_textures_are_read_with_their_samplers() {
    let dir = common::temp_dir("tex-files");
    png(&dir.join("quad.png"), 2, 2, |x, y| {
        QUAD[(y * 2 + x) as usize]
    });
    // The quad facing +Y with vt (0, 0) at its -X +Z corner: OBJ's v grows
    // up the image, so the image's top row is at -Z.
    write(
        &dir,
        "quad.obj",
        "mtllib quad.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n\
         usemtl tex\nf 1/1 4/4 3/3 2/2\n",
    );
    write(
        &dir,
        "quad.mtl",
        "newmtl tex\nKa 1 1 1\nKd 0 0 0\nmap_Kd -clamp on quad.png\n",
    );
    // The same quad in glTF, its image a data: URI, sampled nearest and
    // clamped: glTF's t grows down the image.
    let positions: [[f32; 3]; 4] = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ];
    let uvs: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let indices: [u16; 6] = [0, 3, 2, 0, 2, 1];
    let mut bin: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    bin.extend(uvs.iter().flatten().flat_map(|v| v.to_le_bytes()));
    bin.extend(indices.iter().flat_map(|v| v.to_le_bytes()));
    use base64::Engine as _;
    let b64 = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    let image = png_bytes(2, 2, |x, y| QUAD[(y * 2 + x) as usize]);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"indices":2,"material":0}}]}}],
        "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[1,1,1,1],"baseColorTexture":{{"index":0}},"metallicFactor":0}}}}],
        "textures":[{{"source":0,"sampler":0}}],"samplers":[{{"magFilter":9728,"minFilter":9728,"wrapS":33071,"wrapT":33071}}],
        "images":[{{"uri":"data:image/png;base64,{}"}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,0,-1],"max":[1,0,1]}},
        {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC2"}},{{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":32}},{{"buffer":0,"byteOffset":80,"byteLength":12}}],
        "buffers":[{{"byteLength":92,"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
        b64(&image),
        b64(&bin)
    );
    write(&dir, "quad.gltf", &json);
    // Its emissive texture instead, on a black base colour: the emission
    // alone, emissiveFactor x texel.
    let emissive = json.replace(
        r#"{"pbrMetallicRoughness":{"baseColorFactor":[1,1,1,1],"baseColorTexture":{"index":0},"metallicFactor":0}}"#,
        r#"{"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],"metallicFactor":0},"emissiveFactor":[1,0.5,1],"emissiveTexture":{"index":0}}"#,
    );
    assert_ne!(emissive, json);
    write(&dir, "emissive.gltf", emissive);
    let mut r = common::renderer();
    for file in ["quad.obj", "quad.gltf", "emissive.gltf"] {
        let text = format!("{TOP_DOWN}[[object]]\nmesh = \"{file}\"\ncull = \"none\"\n");
        let scene = scene(&dir, &text);
        let o = &scene.objects[0];
        let t = if file == "emissive.gltf" {
            assert!(o.texture.is_none());
            o.emission_texture.as_ref()
        } else {
            o.texture.as_ref()
        };
        let t = t.unwrap_or_else(|| panic!("{file}: no texture"));
        if file != "quad.obj" {
            assert_eq!(t.sampler.mag, shadelab::texture::Filter::Nearest);
            assert_eq!(t.sampler.wrap, [shadelab::texture::Wrap::Clamp; 2]);
        } else {
            assert_eq!(t.sampler.wrap, [shadelab::texture::Wrap::Clamp; 2]);
        }
        let meshes = mesh::build_all(&scene).unwrap();
        let reference = raster::render(&scene, &meshes);
        // Each quarter's pixel nearest the edge is its texel alone (the
        // clamped neighbour is itself), times the material's ambient (MTL
        // Ka 1; glTF's 0.3 x base colour), or its emission.
        let factor = match file {
            "quad.obj" => [1.0; 3],
            "quad.gltf" => [0.3; 3],
            _ => [1.0, 0.5, 1.0],
        };
        for (x, y, texel) in [(15, 15, 0), (48, 15, 1), (15, 48, 2), (48, 48, 3)] {
            let expected: [f64; 3] =
                std::array::from_fn(|c| f64::from(QUAD[texel][c]) / 255.0 * factor[c]);
            common::assert_rgb(&reference.image, x, y, expected, 1.0);
        }
        if let Some(r) = r.as_mut() {
            let gpu = r.render_with_depth(&scene, &meshes).unwrap();
            common::assert_close(file, &gpu, &reference, 1.0, 0.0);
        }
    }
}

/// An OBJ quad facing +Y, its vt (0, 0) at the -X +Z corner, with the
/// material `mtl` of `name.mtl`.
fn obj_quad(dir: &Path, name: &str, mtl: &str) {
    write(
        dir,
        &format!("{name}.obj"),
        format!(
            "mtllib {name}.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n\
             usemtl m\nf 1/1 4/4 3/3 2/2\n"
        ),
    );
    write(dir, &format!("{name}.mtl"), format!("newmtl m\n{mtl}"));
}

#[test]
fn specular_and_emission_maps_modulate_only_their_terms() {
    let dir = common::temp_dir("tex-terms");
    png(&dir.join("quad.png"), 2, 2, |x, y| {
        QUAD[(y * 2 + x) as usize]
    });
    // The emission map: Ke x texel, whatever the lights.
    obj_quad(
        &dir,
        "emit",
        "Ka 0 0 0\nKd 0 0 0\nKe 1 1 1\nmap_Ke -clamp on quad.png\n",
    );
    // The specular map under a light straight above (N.H = 1 with the
    // viewer straight above too): Ks x the light's specular x texel; the
    // diffuse stays untextured grey.
    obj_quad(
        &dir,
        "spec",
        "Ka 0 0 0\nKd 0.2 0.2 0.2\nKs 0.8 0.8 0.8\nNs 10\nmap_Ks -clamp on quad.png\n",
    );
    let light = "[[light]]\ntype = \"directional\"\nto_light = [0, 1, 0]\n";
    let mut r = common::renderer();
    for (file, expected) in [
        ("emit.obj", [1.0, 0.0, 0.0, 1.0]),
        ("spec.obj", [0.8, 0.2, 0.0, 1.0]),
    ] {
        for shading in ["flat", "gouraud", "phong"] {
            let text = format!(
                "{TOP_DOWN}[lighting]\nlocal_viewer = false\n{light}[[object]]\nmesh = \"{file}\"\nshading = \"{shading}\"\n"
            )
            .replace("[lighting]\nglobal_ambient = [1, 1, 1]\n", "");
            let scene = scene(&dir, &text);
            let o = &scene.objects[0];
            assert!(o.texture.is_none(), "{file}: only its own map");
            let meshes = mesh::build_all(&scene).unwrap();
            let reference = raster::render(&scene, &meshes);
            // Red texel top-left: emission (1, 0, 0); the specular map adds
            // 0.8 x (1, 0, 0) to the diffuse 0.2 grey.
            let [spec, diffuse, _, _] = expected;
            let want = if file == "emit.obj" {
                [1.0, 0.0, 0.0]
            } else {
                [diffuse + spec, diffuse, diffuse]
            };
            common::assert_rgb(&reference.image, 15, 15, want, 1.0);
            if let Some(r) = r.as_mut() {
                let gpu = r.render_with_depth(&scene, &meshes).unwrap();
                common::assert_close(&format!("{file} {shading}"), &gpu, &reference, 1.0, 0.0);
            }
        }
    }
}

#[test]
fn missing_and_bad_textures_are_located_or_warned() {
    let dir = common::temp_dir("tex-bad");
    let dir_s = dir.to_str().unwrap();
    // A scene's own texture must be there: refused at the key.
    let text = "[[object]]\nmesh = \"plane\"\ntexture = \"nowhere.png\"\n";
    let e = Scene::parse(&dir.join("s.toml"), text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("s.toml:3:11") && e.contains("texture") && e.contains("nowhere.png"),
        "{e}"
    );
    // Not an image: named as such.
    write(&dir, "text.png", "not an image");
    let text = "[[object]]\nmesh = \"plane\"\ntexture = \"text.png\"\n";
    let e = Scene::parse(&dir.join("s.toml"), text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("s.toml:3:11") && e.contains("PNG or JPEG"),
        "{e}"
    );
    // A file's material's texture that is missing: drawn untextured, said.
    write(&dir, "q.obj", "mtllib q.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n");
    write(
        &dir,
        "q.mtl",
        "newmtl m\nKd 1 1 1\nmap_Kd -s 2 2 1 gone.png\n",
    );
    let mut s = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"q.obj\"\n").unwrap();
    quality::resolve(&mut s).unwrap();
    assert!(s.objects[0].texture.is_none());
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("gone.png") && w.contains("without its texture")),
        "{:?}",
        s.warnings
    );
    // ... and the option it does not read, named.
    assert!(
        s.warnings.iter().any(|w| w.contains("map_Kd -s")),
        "{:?}",
        s.warnings
    );
    // A texture on a mesh without coordinates: drawn without it, said.
    png(&dir.join("t.png"), 2, 2, |_, _| [9; 3]);
    write(&dir, "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let s = scene(
        &dir,
        "[[object]]\nmesh = \"tri.obj\"\ntexture = \"t.png\"\n",
    );
    let meshes = mesh::build_all(&s).unwrap();
    let plan = shadelab::plan::plan(&s, &meshes, &shadelab::plan::Limits::lavapipe()).unwrap();
    assert_eq!(plan.objects[0].textures, [None; 3]);
    assert!(
        plan.scene
            .warnings
            .iter()
            .any(|w| w.contains("no texture coordinates")),
        "{:?}",
        plan.scene.warnings
    );
    // A ray-cast sphere has no coordinates: refused where it is asked for.
    let text = "[[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\ntexture = \"t.png\"\n";
    let e = Scene::parse(&dir.join("s.toml"), text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ray-cast sphere has no texture coordinates"),
        "{e}"
    );
    // A texture is an input: -o may not replace it (exit 2, untouched).
    write(
        &dir,
        "s.toml",
        "[[object]]\nmesh = \"plane\"\ntexture = \"t.png\"\n",
    );
    let before = std::fs::read(dir.join("t.png")).unwrap();
    let out = common::shadelab(&[
        "render",
        &format!("{dir_s}/s.toml"),
        "-o",
        &format!("{dir_s}/t.png"),
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read(dir.join("t.png")).unwrap(), before);
}

/// `render --watch` watches a scene's texture images as it watches the
/// scene: a new image is rendered again, and the output changes.
#[test]
fn watch_renders_again_when_a_texture_changes() {
    let dir = common::temp_dir("tex-watch");
    png(&dir.join("t.png"), 2, 2, |_, _| [200, 0, 0]);
    let text = format!(
        "{TOP_DOWN}[[object]]\nmesh = \"plane\"\ntexture = \"t.png\"\ntexture_filter = \"nearest\"\n{UNLIT}"
    );
    write(&dir, "s.toml", text);
    let watcher = common::Spawned::new(
        &[
            "render",
            "s.toml",
            "-o",
            "out.png",
            "--watch",
            "--watch-exit-after",
            "2",
            "--validation",
        ],
        Some(&dir),
    );
    let first = watcher.next_line();
    if !first.starts_with('[') && !common::require_gpu() {
        eprintln!("skipped: {first}");
        return;
    }
    assert!(first.contains("] rendered"), "{first}");
    let red = std::fs::read(dir.join("out.png")).unwrap();
    // A new image in the texture's place (written beside it, then renamed
    // over it, as editors save).
    png(&dir.join("new.png"), 2, 2, |_, _| [0, 0, 200]);
    std::fs::rename(dir.join("new.png"), dir.join("t.png")).unwrap();
    let second = watcher.next_line();
    assert!(second.contains("] rendered"), "{second}");
    let blue = std::fs::read(dir.join("out.png")).unwrap();
    assert_ne!(red, blue, "the output follows the texture");
    let image = shadelab::input::read_png(&dir.join("out.png")).unwrap();
    common::assert_rgb(&image, 32, 32, [0.0, 0.0, 200.0 / 255.0], 0.0);
}
