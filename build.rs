//! Compiles every shader in `glsl/` to SPIR-V with shaderc.
//!
//! Shared code lives in `glsl/*.glsl` include files (the lighting formula is
//! written once, in `lighting.glsl`, for both the per-vertex and the
//! per-fragment path). Each stage source is compiled once per variant: the
//! shading mode (flat, Gouraud, Phong) and the interpolation (perspective or
//! screen-linear) select different interface blocks, so they are macros; light
//! count and specular model are specialization constants set at pipeline time.
//! The SPIR-V goes to `OUT_DIR` and is embedded by `src/shaders.rs`.

use std::fs;
use std::path::{Path, PathBuf};

// The one list of mesh shader variants, shared with `src/shaders`.
include!("src/shaders/variants.rs");

fn main() {
    let glsl = Path::new("glsl");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=glsl");
    println!("cargo:rerun-if-changed=src/shaders/variants.rs");

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut failures = Vec::new();
    let mut entries: Vec<PathBuf> = fs::read_dir(glsl)
        .expect("read glsl/")
        .map(|e| e.expect("glsl/ entry").path())
        .collect();
    entries.sort();

    for path in &entries {
        println!("cargo:rerun-if-changed={}", path.display());
        let Some(kind) = stage_kind(path) else {
            continue;
        };
        let source = fs::read_to_string(path).expect("read shader");
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let ext = path.extension().unwrap().to_string_lossy().into_owned();
        let variants: Vec<(String, Vec<&str>)> = if stem == "mesh" {
            MESH_VARIANTS
                .iter()
                .map(|v| (format!("{stem}_{}", v.name), v.macros()))
                .collect()
        } else {
            vec![(stem.clone(), Vec::new())]
        };
        for (name, macros) in variants {
            let options = compile_options(&macros);
            // The crate-relative path is the input name, so errors read `glsl/FILE:LINE: ...`.
            let input_name = format!("glsl/{}", path.file_name().unwrap().to_string_lossy());
            match compiler.compile_into_spirv(&source, kind, &input_name, "main", Some(&options)) {
                Ok(artifact) => {
                    let out = out_dir.join(format!("{name}.{ext}.spv"));
                    fs::write(&out, artifact.as_binary_u8()).expect("write SPIR-V");
                }
                Err(err) => failures.push(format!("[{}] {err}", macros.join(" "))),
            }
        }
    }

    write_spirv_table(&out_dir);

    if !failures.is_empty() {
        for failure in &failures {
            eprintln!("{failure}");
        }
        panic!(
            "{} shader compilation(s) failed:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }
}

/// `MESH_SPIRV`: each variant's (vertex, fragment) SPIR-V, in `MESH_VARIANTS` order.
fn write_spirv_table(out_dir: &Path) {
    let mut table =
        String::from("pub const MESH_SPIRV: [(&[u8], &[u8]); MESH_VARIANTS.len()] = [\n");
    for v in MESH_VARIANTS {
        let spv = |ext: &str| {
            let path = out_dir.join(format!("mesh_{}.{ext}.spv", v.name));
            format!("include_bytes!({:?})", path.display().to_string())
        };
        table.push_str(&format!("    ({}, {}),\n", spv("vert"), spv("frag")));
    }
    table.push_str("];\n");
    fs::write(out_dir.join("mesh_spirv.rs"), table).expect("write mesh_spirv.rs");
}

fn stage_kind(path: &Path) -> Option<shaderc::ShaderKind> {
    match path.extension()?.to_str()? {
        "vert" => Some(shaderc::ShaderKind::Vertex),
        "frag" => Some(shaderc::ShaderKind::Fragment),
        "comp" => Some(shaderc::ShaderKind::Compute),
        _ => None,
    }
}

fn compile_options(macros: &[&str]) -> shaderc::CompileOptions<'static> {
    let mut options = shaderc::CompileOptions::new().expect("shaderc options");
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_1 as u32,
    );
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    options.set_warnings_as_errors();
    for m in macros {
        options.add_macro_definition(m, None);
    }
    options.set_include_callback(|requested, _kind, requester, _depth| {
        let path = Path::new("glsl").join(requested);
        println!("cargo:rerun-if-changed={}", path.display());
        match fs::read_to_string(&path) {
            Ok(content) => Ok(shaderc::ResolvedInclude {
                resolved_name: format!("glsl/{requested}"),
                content,
            }),
            Err(e) => Err(format!("{requester}: cannot include {requested}: {e}")),
        }
    });
    options
}
