//! Turns a scene and its meshes into one GPU frame: f32 vertex data, the
//! frame's eye-space lights, each object's matrices (computed in f64), and
//! one draw per object with its material as push constants.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4, DVec3};

use crate::error::{Error, FileLoc, Result};
use crate::light::GpuFrame;
use crate::light::LightKind;
use crate::material::{GpuDraw, GpuMaterial};
use crate::mesh::Mesh;
use crate::quantize::{self, expand_to_8};
use crate::rendered::RenderedImage;
use crate::scene::camera::Lens;
use crate::scene::{ColorSpace, Cull, Interpolation, OutputFormat, Scene, SpecularModel, Surface};
use crate::vk::{self, Draw, FrameInput, Gpu, MessageLog, PipelineKey, Validation};

/// `Object` in `glsl/mesh.vert`, std430: column-major matrices.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuObject {
    pub mvp: [[f32; 4]; 4],
    pub model_view: [[f32; 4]; 4],
    /// The normal matrix in the upper-left 3x3.
    pub normal: [[f32; 4]; 4],
    /// Eye to object space (ray-cast spheres).
    pub inverse_model_view: [[f32; 4]; 4],
}

fn to_f32(m: &DMat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d().map(|c| c.map(|x| x as f32))
}

impl GpuObject {
    pub fn new(t: &crate::scene::camera::Transforms) -> Self {
        let n: DMat3 = t.normal;
        Self {
            mvp: to_f32(&t.mvp),
            model_view: to_f32(&t.model_view),
            normal: to_f32(&DMat4::from_mat3(n)),
            inverse_model_view: to_f32(&t.model_view.inverse()),
        }
    }
}

/// How to set up the renderer.
#[derive(Debug, Clone, Default)]
pub struct RendererOptions {
    pub validation: Validation,
    /// `--device N|NAME`; `None` picks the best suitable device.
    pub device: Option<String>,
}

pub struct Renderer {
    gpu: Gpu,
    log: Arc<MessageLog>,
}

impl Renderer {
    pub fn new(options: &RendererOptions) -> Result<Renderer> {
        let instance = vk::Instance::new(options.validation)?;
        let log = instance.log();
        let devices = vk::enumerate(&instance)?;
        let info = vk::choose(&devices, options.device.as_deref())?;
        let device = vk::Device::new(instance, info)?;
        Ok(Renderer {
            gpu: Gpu::new(device)?,
            log,
        })
    }

    /// The validation messages of this renderer's instance. The log outlives
    /// the renderer, so messages from its destruction can be read too.
    pub fn log(&self) -> Arc<MessageLog> {
        self.log.clone()
    }

    pub fn device_info(&self) -> &vk::DeviceInfo {
        self.gpu.device().info()
    }

    /// Makes an API mistake on purpose (for the tests of the validation net).
    #[doc(hidden)]
    pub fn inject_fault(&mut self, fault: vk::Fault) -> Result<()> {
        self.gpu.inject_fault(fault)
    }

    /// Renders `scene`, whose objects' meshes are `meshes` (from `mesh::build_all`).
    pub fn render(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<RenderedImage> {
        self.render_frame(scene, meshes, false)
    }

    /// Like `render`, and also reads back the depth buffer (for coverage).
    pub fn render_with_depth(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<RenderedImage> {
        self.render_frame(scene, meshes, true)
    }

    fn render_frame(
        &mut self,
        scene: &Scene,
        meshes: &[Mesh],
        read_depth: bool,
    ) -> Result<RenderedImage> {
        let prepared = self.prepare(scene, meshes)?;
        self.read(&prepared, read_depth)
    }

    /// Draws a prepared frame and reads it back (with depth, if asked).
    pub fn read(&mut self, p: &Prepared, read_depth: bool) -> Result<RenderedImage> {
        let read_depth = read_depth || p.dither_on_host;
        let out = self.gpu.draw(&p.resident, true, read_depth)?;
        let mut image = RenderedImage {
            width: p.width,
            height: p.height,
            rgba: Vec::new(),
            gpu_ms: out.gpu_ns.map(|ns| ns / 1e6),
            triangles: p.triangles,
            draws: p.draws,
            depth: out.depth,
            format: p.format,
            rgba16: None,
            quantized_on_host: p.target != vk_format(p.format),
        };
        decode(&mut image, p.target, &out.colour, p.dither);
        Ok(image)
    }

    /// Draws a prepared frame without reading it back: for benchmarks.
    /// Returns the GPU time of the render pass in ms.
    pub fn draw(&mut self, p: &Prepared) -> Result<Option<f64>> {
        Ok(self
            .gpu
            .draw(&p.resident, false, false)?
            .gpu_ns
            .map(|ns| ns / 1e6))
    }

    /// Uploads a scene's meshes, matrices, lights and materials to the device
    /// and builds its pipelines, ready to be drawn any number of times.
    pub fn prepare(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<Prepared> {
        assert_eq!(scene.objects.len(), meshes.len(), "one mesh per object");
        let (width, height) = (scene.output.width, scene.output.height);
        let limit = self.gpu.device().max_image_side();
        if width > limit || height > limit {
            return Err(Error::input(
                FileLoc::file(&scene.path),
                format!("image size {width}x{height} exceeds this device's limit of {limit} pixels a side"),
            ));
        }

        // The target: the scene's format where the device renders to it, else
        // 16 bits a channel, quantised on the host by the same rule.
        let format = scene.output.format;
        let native = vk_format(format);
        let on_device = self.gpu.device().supports_colour_target(native);
        let target = if on_device {
            native
        } else {
            vk::Format::R16G16B16A16_UNORM
        };
        let dither_on_host = scene.output.dither && !on_device;

        let mut vertices: Vec<f32> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut objects = Vec::with_capacity(meshes.len());
        let mut draws = Vec::with_capacity(meshes.len());

        for (index, (object, mesh)) in scene.objects.iter().zip(meshes).enumerate() {
            let base_vertex = (vertices.len() / 6) as i32;
            for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
                vertices.extend([p.x, p.y, p.z, n.x, n.y, n.z].map(|x| x as f32));
            }
            let first_index = indices.len() as u32;
            indices.extend_from_slice(&mesh.indices);
            objects.push(GpuObject::new(&scene.transforms(object)));
            let lights = object.light_range(scene.lights.len());
            let kinds = &scene.lights[lights.clone()];
            let general = !scene.lighting.specialize;
            draws.push(Draw {
                key: PipelineKey {
                    shading: object.shading,
                    interpolation: match object.surface {
                        Surface::RayCast => Interpolation::Perspective,
                        Surface::Mesh => object.interpolation,
                    },
                    specular_phong: object.model == SpecularModel::Phong,
                    local_viewer: scene.lighting.local_viewer,
                    light_count: if general { 0 } else { lights.len() as u32 },
                    cull_back: object.cull == Cull::Back,
                    format: target,
                    encode_srgb: scene.output.color_space == ColorSpace::Srgb,
                    dither: scene.output.dither && on_device,
                    levels: format.levels(),
                    general,
                    any_positional: general
                        || kinds
                            .iter()
                            .any(|l| !matches!(l.kind, LightKind::Directional { .. })),
                    any_spot: general
                        || kinds
                            .iter()
                            .any(|l| matches!(l.kind, LightKind::Spot { .. })),
                    first_light: if general { 0 } else { lights.start as u32 },
                    ray_cast: object.surface == Surface::RayCast,
                    orthographic: matches!(scene.camera.lens, Lens::Orthographic { .. }),
                },
                first_index,
                index_count: mesh.indices.len() as u32,
                vertex_offset: base_vertex,
                object: index as u32,
                constants: GpuDraw {
                    material: GpuMaterial::from(&object.material),
                    lights: [lights.start as u32, lights.len() as u32, index as u32, 0],
                },
                viewport: object.viewport_in(width, height),
            });
        }
        let frame = GpuFrame::new(scene.lighting.global_ambient, &scene.eye_lights());
        let bg = quantize::encode(
            scene.output.background.clamp(DVec3::ZERO, DVec3::ONE),
            scene.output.color_space,
        );
        let input = FrameInput {
            width,
            height,
            clear: [bg.x as f32, bg.y as f32, bg.z as f32, 1.0],
            format: target,
            vertices: bytemuck::cast_slice(&vertices),
            indices: &indices,
            frame: bytemuck::bytes_of(&frame),
            objects: bytemuck::cast_slice(&objects),
            draws: &draws,
        };
        Ok(Prepared {
            resident: self.gpu.upload(&input)?,
            width,
            height,
            format,
            target,
            dither: scene.output.dither,
            dither_on_host,
            triangles: indices.len() / 3,
            draws: draws.len(),
        })
    }
}

/// A scene resident on the device (`Renderer::prepare`), to be drawn or read.
pub struct Prepared {
    resident: vk::Resident,
    pub width: u32,
    pub height: u32,
    pub format: OutputFormat,
    target: vk::Format,
    dither: bool,
    dither_on_host: bool,
    pub triangles: usize,
    pub draws: usize,
}

/// The Vulkan format each output format renders to.
pub fn vk_format(format: OutputFormat) -> vk::Format {
    use vk::Format;
    match format {
        OutputFormat::Rgba8 => Format::R8G8B8A8_UNORM,
        OutputFormat::Rgb565 => Format::R5G6B5_UNORM_PACK16,
        OutputFormat::Rgb5a1 => Format::R5G5B5A1_UNORM_PACK16,
        OutputFormat::Rgba16 => Format::R16G16B16A16_UNORM,
    }
}

/// Fills `image.rgba` (8 bits, low depths expanded by bit replication) and,
/// for 16-bit output, `image.rgba16`, from the target's texels. A 16-bit
/// target standing in for an unsupported format is quantised here, dithering
/// covered pixels as the shader would.
fn decode(image: &mut RenderedImage, target: vk::Format, texels: &[u8], dither: bool) {
    use vk::Format;
    let bits = image.format.bits();
    let pixel = |levels: [u32; 3]| {
        [
            expand_to_8(levels[0], bits[0]),
            expand_to_8(levels[1], bits[1]),
            expand_to_8(levels[2], bits[2]),
            255,
        ]
    };
    let halves = || {
        texels
            .chunks_exact(2)
            .map(|b| u32::from(u16::from_le_bytes([b[0], b[1]])))
    };
    image.rgba = match target {
        Format::R8G8B8A8_UNORM => texels.to_vec(),
        Format::R5G6B5_UNORM_PACK16 => halves()
            .flat_map(|v| pixel([v >> 11, (v >> 5) & 63, v & 31]))
            .collect(),
        Format::R5G5B5A1_UNORM_PACK16 => halves()
            .flat_map(|v| pixel([v >> 11, (v >> 6) & 31, (v >> 1) & 31]))
            .collect(),
        _ => {
            let wide: Vec<u16> = halves().map(|v| v as u16).collect();
            let width = image.width as usize;
            let covered = image.coverage();
            let out = wide
                .chunks_exact(4)
                .enumerate()
                .flat_map(|(i, p)| {
                    if image.format == OutputFormat::Rgba16 {
                        return pixel([p[0], p[1], p[2]].map(u32::from));
                    }
                    let c = DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / 65535.0;
                    let d = dither && covered.as_ref().is_some_and(|c| c[i]);
                    pixel(quantize::quantize(c, i % width, i / width, image.format, d))
                })
                .collect();
            if image.format == OutputFormat::Rgba16 {
                image.rgba16 = Some(wide);
            }
            out
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A device that cannot render rgb565 renders 16 bits a channel; the host
    /// quantises by the shader's rule, so both paths agree.
    #[test]
    fn the_host_fallback_quantises_like_the_shader() {
        let values = [0.0, 0.1234, 0.5, 0.77, 1.0];
        let mut texels = Vec::new();
        for v in values {
            for _ in 0..3 {
                texels.extend_from_slice(&((v * 65535.0f64).round() as u16).to_le_bytes());
            }
            texels.extend_from_slice(&u16::MAX.to_le_bytes());
        }
        let mut image = RenderedImage::from_rgba(5, 1, vec![0; 20]);
        image.format = OutputFormat::Rgb565;
        decode(&mut image, vk::Format::R16G16B16A16_UNORM, &texels, false);
        for (i, v) in values.iter().enumerate() {
            let levels = quantize::quantize(DVec3::splat(*v), i, 0, OutputFormat::Rgb565, false);
            assert_eq!(image.rgba[i * 4], expand_to_8(levels[0], 5), "{v}");
            assert_eq!(image.rgba[i * 4 + 1], expand_to_8(levels[1], 6), "{v}");
        }
        assert!(image.rgba16.is_none(), "only rgba16 output keeps 16 bits");
    }

    #[test]
    fn packed_texels_decode_by_their_bit_layouts() {
        // R5G6B5: r = 31, g = 0, b = 16; R5G5B5A1: r = 0, g = 31, b = 1, a = 1.
        let r565: u16 = (31 << 11) | 16;
        let r5551: u16 = (31 << 6) | (1 << 1) | 1;
        let mut image = RenderedImage::from_rgba(1, 1, vec![0; 4]);
        image.format = OutputFormat::Rgb565;
        decode(
            &mut image,
            vk::Format::R5G6B5_UNORM_PACK16,
            &r565.to_le_bytes(),
            false,
        );
        assert_eq!(image.rgba, [255, 0, expand_to_8(16, 5), 255]);
        image.format = OutputFormat::Rgb5a1;
        decode(
            &mut image,
            vk::Format::R5G5B5A1_UNORM_PACK16,
            &r5551.to_le_bytes(),
            false,
        );
        assert_eq!(image.rgba, [0, 255, expand_to_8(1, 5), 255]);
    }
}
