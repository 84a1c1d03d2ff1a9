//! Turns a scene and its meshes into one GPU frame: f32 vertex data, the
//! frame's eye-space lights, each object's matrices (computed in f64), and
//! one draw per object with its material as push constants.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4};

use crate::error::{Error, FileLoc, Result};
use crate::light::GpuFrame;
use crate::material::{GpuDraw, GpuMaterial};
use crate::mesh::Mesh;
use crate::scene::{Cull, Scene, SpecularModel};
use crate::vk::{self, Draw, FrameInput, Gpu, MessageLog, PipelineKey, Validation};

/// `Object` in `glsl/mesh.vert`, std430: column-major matrices.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuObject {
    pub mvp: [[f32; 4]; 4],
    pub model_view: [[f32; 4]; 4],
    /// The normal matrix in the upper-left 3x3.
    pub normal: [[f32; 4]; 4],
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

/// A rendered image with what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedImage {
    pub width: u32,
    pub height: u32,
    /// RGBA8, top row first.
    pub rgba: Vec<u8>,
    /// GPU time of the render pass, from the timestamp pair around it.
    pub gpu_ms: Option<f64>,
    pub triangles: usize,
    /// Draw calls recorded (all in one command buffer and one render pass).
    pub draws: usize,
    /// Depth per pixel (1.0: nothing drawn), when asked for (`render_with_depth`).
    pub depth: Option<Vec<f32>>,
}

impl RenderedImage {
    /// Which pixels geometry covers, from the depth buffer.
    pub fn coverage(&self) -> Option<Vec<bool>> {
        self.depth
            .as_ref()
            .map(|d| d.iter().map(|z| *z < 1.0).collect())
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.rgba[i..i + 4].try_into().unwrap()
    }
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
        assert_eq!(scene.objects.len(), meshes.len(), "one mesh per object");
        let (width, height) = (scene.output.width, scene.output.height);
        let limit = self.gpu.device().max_image_side();
        if width > limit || height > limit {
            return Err(Error::input(
                FileLoc::file(&scene.path),
                format!("image size {width}x{height} exceeds this device's limit of {limit} pixels a side"),
            ));
        }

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
            objects.push(GpuObject::new(&scene.camera.transforms(&object.transform)));
            let lights = object.light_range(scene.lights.len());
            draws.push(Draw {
                key: PipelineKey {
                    shading: object.shading,
                    interpolation: object.interpolation,
                    specular_phong: object.model == SpecularModel::Phong,
                    local_viewer: scene.lighting.local_viewer,
                    light_count: lights.len() as u32,
                    cull_back: object.cull == Cull::Back,
                },
                first_index,
                index_count: mesh.indices.len() as u32,
                vertex_offset: base_vertex,
                object: index as u32,
                constants: GpuDraw {
                    material: GpuMaterial::from(&object.material),
                    lights: [lights.start as u32, 0, 0, 0],
                },
                viewport: object.viewport_in(width, height),
            });
        }
        let frame = GpuFrame::new(scene.lighting.global_ambient, &scene.eye_lights());
        let bg = scene.output.background;
        let input = FrameInput {
            width,
            height,
            clear: [bg.x as f32, bg.y as f32, bg.z as f32, 1.0],
            vertices: bytemuck::cast_slice(&vertices),
            indices: &indices,
            frame: bytemuck::bytes_of(&frame),
            objects: bytemuck::cast_slice(&objects),
            draws: &draws,
            read_depth,
        };
        let out = self.gpu.render(&input)?;
        Ok(RenderedImage {
            width,
            height,
            rgba: out.rgba,
            gpu_ms: out.gpu_ns.map(|ns| ns / 1e6),
            triangles: indices.len() / 3,
            draws: draws.len(),
            depth: out.depth,
        })
    }
}
