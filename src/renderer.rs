//! Turns a scene and its meshes into one GPU frame: f32 vertex data, the
//! frame's eye-space lights, each object's matrices (computed in f64), and
//! one draw per object with its material as push constants.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4, DVec3};

use crate::error::{Error, Result};
use crate::light::LightKind;
use crate::light::{GpuFrame, GpuLight};
use crate::material::{GpuDraw, GpuMaterial};
use crate::mesh::Mesh;
use crate::optics::{ViewImages, ViewKind};
use crate::quantize;
use crate::rendered::RenderedImage;
use crate::scene::camera::Lens;
use crate::scene::{ColorSpace, Interpolation, OutputFormat, Scene, SpecularModel, Surface};
use crate::vk::conv::{self, decode, vk_format};
use crate::vk::{self, Draw, FrameInput, Gpu, MessageLog, PipelineKey, Validation, Vertex};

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
    /// How multisampled frames are resolved (`vk::ResolveMethod` says which
    /// suits what). The default, `Subpass`, suits a scene drawn once; a
    /// caller that draws one many times should take `Attachment`.
    pub resolve: vk::ResolveMethod,
}

pub struct Renderer {
    gpu: Gpu,
    log: Arc<MessageLog>,
    /// Unique to this renderer, and stamped on what it prepares: a prepared
    /// frame holds this device's handles and must not reach another.
    id: u64,
    timings: Timings,
    /// What the last `quality = "auto"` shadow-map fit measured.
    shadow_fit: Option<ShadowFit>,
}

/// How `quality = "auto"` chose a shadow map size by measuring
/// (`Renderer::prepare`): each size tried, with the share of covered pixels
/// on which the frame at that size and at twice it differ by more than the
/// tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowFit {
    pub tried: Vec<(u32, f64)>,
    pub chosen: u32,
}

/// The share of covered pixels a shadow map's error may take under
/// `quality = "auto"`: half the 1% a P99 within the tolerance allows, the
/// other half left to tessellation and shading. A map's edge moves by up to a
/// texel, and halves with each doubling, so its error is taken as twice what
/// the frame changes when the map doubles (the error of the finer map is at
/// most about as large again, and so on, halving).
pub const SHADOW_ERROR_SHARE: f64 = 0.005;

/// Where a renderer's host time went, in ms, summed over its frames: what a
/// command reports with `--timings`.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    /// Creating the instance (loader, layers) and choosing a device.
    pub instance_ms: f64,
    /// Creating the logical device, allocator, command pool and layouts.
    pub device_ms: f64,
    /// Making pipelines (shader compilation happens here).
    pub pipelines_ms: f64,
    /// Laying out and uploading vertices, indices, uniforms and matrices.
    pub upload_ms: f64,
    /// Recording, submitting and waiting for frames (and their copies).
    pub draw_ms: f64,
    /// Decoding read-back texels into images.
    pub readback_ms: f64,
}

impl Timings {
    /// Adds `t`'s phases to these (a total over several renderers).
    pub fn add(&mut self, t: &Timings) {
        self.instance_ms += t.instance_ms;
        self.device_ms += t.device_ms;
        self.pipelines_ms += t.pipelines_ms;
        self.upload_ms += t.upload_ms;
        self.draw_ms += t.draw_ms;
        self.readback_ms += t.readback_ms;
    }

    /// Each phase with its name, in the order a frame goes through them.
    pub fn phases(&self) -> [(&'static str, f64); 6] {
        [
            ("instance", self.instance_ms),
            ("device", self.device_ms),
            ("pipelines", self.pipelines_ms),
            ("upload", self.upload_ms),
            ("draw", self.draw_ms),
            ("readback", self.readback_ms),
        ]
    }
}

/// The most bytes a frame's reflection views may take (they are packed on
/// the host, then uploaded): 1 GiB, 21 cube maps of 1024 texels.
pub const MAX_VIEW_BYTES: u64 = 1 << 30;

/// The next `Renderer::id`.
static NEXT_RENDERER: AtomicU64 = AtomicU64::new(0);

impl Renderer {
    pub fn new(options: &RendererOptions) -> Result<Renderer> {
        let start = Instant::now();
        let instance = vk::Instance::new(options.validation)?;
        let log = instance.log();
        let devices = vk::enumerate(&instance)?;
        let info = vk::choose(&devices, options.device.as_deref())?;
        let instance_ms = ms_since(start);
        let start = Instant::now();
        let device = vk::Device::new(instance, info)?;
        let gpu = Gpu::new(device, options.resolve)?;
        Ok(Renderer {
            gpu,
            log,
            id: NEXT_RENDERER.fetch_add(1, Ordering::Relaxed),
            timings: Timings {
                instance_ms,
                device_ms: ms_since(start),
                ..Timings::default()
            },
            shadow_fit: None,
        })
    }

    /// Where this renderer's host time has gone so far.
    pub fn timings(&self) -> Timings {
        Timings {
            pipelines_ms: self.gpu.pipeline_ms,
            upload_ms: self.timings.upload_ms - self.gpu.pipeline_ms,
            ..self.timings
        }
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
    #[cfg(feature = "fault-injection")]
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

    /// The colour target for a scene, and whether it is the scene's own
    /// format: that format where the device renders to it, else 16 bits a
    /// channel, quantised on the host by the same rule. With multisampling,
    /// coverage is read from the resolved alpha, so a format without a full
    /// alpha channel (rgb565, rgb5a1) renders to the 16-bit target too.
    fn target_for(&self, scene: &Scene) -> Result<(vk::Format, bool)> {
        let (format, samples) = (scene.output.format, scene.output.samples);
        let native = vk_format(format);
        let has_alpha = matches!(format, OutputFormat::Rgba8 | OutputFormat::Rgba16);
        let device = self.gpu.device();
        // A backdrop is laid in on the host before the image is quantised:
        // 16 bits a channel until then.
        let on_device = device.supports_color_target(native)
            && (samples == 1 || has_alpha)
            && !scene.environment_background;
        let target = if on_device {
            native
        } else {
            vk::Format::R16G16B16A16_UNORM
        };
        if !device.supports_samples(target, samples) {
            return Err(Error::Usage(format!(
                "{}: samples = {samples}: this device cannot render {target:?} with {samples} samples a pixel; use fewer",
                scene.path.display()
            )));
        }
        Ok((target, on_device))
    }

    /// Refuses a frame whose buffers and images would not fit in half the
    /// device's local memory, before anything is allocated on it.
    fn check_device_memory(&self, scene: &Scene, meshes: &[Mesh]) -> Result<()> {
        let vertices: u64 = meshes.iter().map(|m| m.positions.len() as u64).sum();
        let indices: u64 = meshes.iter().map(|m| m.indices.len() as u64).sum();
        let geometry = vertices * std::mem::size_of::<Vertex>() as u64 + indices * 4;
        // Colour (at most 8 bytes a texel) and depth (4), and their readbacks;
        // with multisampling, the samples besides.
        let pixels = u64::from(scene.output.width) * u64::from(scene.output.height);
        let samples = u64::from(scene.output.samples);
        let images = pixels * (2 + if samples > 1 { samples } else { 0 }) * (8 + 4);
        let available = self.gpu.device().device_local_bytes() / 2;
        let (views, cubes, planes) = ViewImages::bytes_for(scene);
        let layers = self.gpu.device().max_image_layers();
        if 6 * cubes as u32 > layers || 2 * planes as u32 > layers {
            return Err(Error::Usage(format!(
                "{}: {cubes} objects are cube-mapped (six layers each) and {planes} planar (two \
                 each); this device's images hold {layers} layers, so at most {} and {}: let \
                 fewer objects reflect or refract",
                scene.path.display(),
                layers / 6,
                layers / 2
            )));
        }
        if views > available.min(MAX_VIEW_BYTES) {
            return Err(Error::Usage(format!(
                "{}: the reflection views need {} MiB ({cubes} cube-mapped object(s), 6 faces of \
                 {2} x {2} each; {planes} planar one(s), 2 views of the image size each); the \
                 budget is {3} MiB: lower [lighting] cube_map, or the image size",
                scene.path.display(),
                views >> 20,
                scene.lighting.cube_map,
                available.min(MAX_VIEW_BYTES) >> 20
            )));
        }
        if geometry + images > available {
            return Err(Error::input(
                scene.output.size_at.clone(),
                format!(
                    "this frame needs {} MiB of device memory ({} MiB of geometry, {} MiB of images); \
                     the budget is half the device's {} MiB",
                    (geometry + images) >> 20,
                    geometry >> 20,
                    images >> 20,
                    (available * 2) >> 20
                ),
            ));
        }
        // Shadow maps: a layer each, six for a point light's cube (and a
        // wide spot's), as the plan lays them out.
        if crate::shadows::needs_maps(scene) {
            let layers = crate::shadows::plan(scene, meshes).layers.len() as u64;
            let side = u64::from(scene.lighting.shadow_map);
            let maps = layers * side * side * 4;
            if geometry + images + maps > available {
                return Err(Error::Usage(format!(
                    "{}: the shadow maps need {} MiB ({layers} layer(s) of {side} x {side}) beside \
                     {} MiB of geometry and images; the budget is half the device's {} MiB: lower \
                     [lighting] shadow_map (with quality = \"auto\", raise the tolerance), or let \
                     fewer lights cast shadows",
                    scene.path.display(),
                    maps >> 20,
                    (geometry + images) >> 20,
                    (available * 2) >> 20
                )));
            }
        }
        Ok(())
    }

    /// Refuses a frame another renderer prepared: its buffers and descriptor
    /// set belong to that renderer's device.
    fn check_owner(&self, p: &Prepared) -> Result<()> {
        if p.renderer != self.id {
            return Err(Error::Misuse(
                "this frame was prepared by another Renderer; draw it with the renderer that prepared it"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Draws a prepared frame and reads it back (with depth, if asked).
    pub fn read(&mut self, p: &Prepared, read_depth: bool) -> Result<RenderedImage> {
        self.check_owner(p)?;
        // Alpha is coverage, from the depth buffer: exact whatever the format.
        let read_depth = read_depth || p.dither_on_host || p.alpha || p.backdrop.is_some();
        let start = Instant::now();
        let mut out = self.gpu.draw(&p.resident, true, read_depth)?;
        self.timings.draw_ms += ms_since(start);
        let start = Instant::now();
        // Multisampled depth is not read back: coverage is the resolved alpha.
        let resolved = (p.samples > 1).then(|| conv::resolved_alpha(p.target, &out.color));
        if let Some(backdrop) = &p.backdrop {
            let coverage: Vec<f64> = match (&resolved, &out.depth) {
                (Some(a), _) => a.clone(),
                (None, Some(depth)) => depth
                    .iter()
                    .map(|&z| f64::from(u8::from(z < 1.0)))
                    .collect(),
                (None, None) => unreachable!("a backdrop reads depth"),
            };
            lay_in(&mut out.color, backdrop, &coverage, p.background);
        }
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
            alpha: p.alpha,
            covered: None,
        };
        image.covered = resolved
            .as_ref()
            .map(|a| a.iter().map(|&a| a > 0.0).collect());
        decode(&mut image, p.target, &out.color, p.dither);
        if let Some(a) = &resolved {
            image.finish_resolved(a, p.alpha, p.background);
        } else if p.alpha {
            image.set_alpha_from_coverage();
        }
        self.timings.readback_ms += ms_since(start);
        Ok(image)
    }

    /// Draws a prepared frame without reading it back: for benchmarks.
    /// Returns the GPU time of the render pass in ms.
    pub fn draw(&mut self, p: &Prepared) -> Result<Option<f64>> {
        self.check_owner(p)?;
        let start = Instant::now();
        let out = self.gpu.draw(&p.resident, false, false)?;
        self.timings.draw_ms += ms_since(start);
        Ok(out.gpu_ns.map(|ns| ns / 1e6))
    }

    /// `prepare` for a scene to be seen from several cameras (`set_view`):
    /// back faces are culled by the GPU rather than left out on the host
    /// (and triangles that cover no pixel centre are sent),
    /// and lights are uniforms rather than pipeline constants, since both
    /// depend on the camera. The image from each camera is the same as a
    /// scene prepared for it alone would give.
    pub fn prepare_views(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<Prepared> {
        let scene = for_views(scene);
        if crate::optics::methods(&scene).contains(&Some(crate::optics::Method::Planar)) {
            return Err(Error::Usage(format!(
                "{}: a planar reflector's views follow the camera, so a scene with one cannot be \
                 prepared once for several cameras: prepare it for each, or set [lighting] \
                 reflection_method = \"cube-map\"",
                scene.path.display()
            )));
        }
        let mut p = self.prepare(&scene, meshes)?;
        p.views = true;
        Ok(p)
    }

    /// Moves a scene made by `prepare_views` to `scene`'s camera (the same
    /// scene otherwise: objects, meshes, lights, output): new matrices and
    /// eye-space lights are written in place; nothing is uploaded again.
    pub fn set_view(&mut self, p: &mut Prepared, scene: &Scene, meshes: &[Mesh]) -> Result<()> {
        self.check_owner(p)?;
        assert!(p.views, "set_view needs a scene from prepare_views");
        let mut scene = for_views(scene);
        if let Some(size) = p.shadow_map {
            scene = with_shadow_map(&scene, size);
        }
        crate::mesh::check_eye_reach(&scene, &p.boxes, "this view's camera")?;
        // The backdrop follows the camera.
        if p.backdrop.is_some() {
            p.backdrop = backdrop(&scene);
        }
        let layout = self.layout(&scene, meshes, p.target, p.on_device, false);
        self.gpu.set_view(
            &mut p.resident,
            bytemuck::bytes_of(&layout.frame),
            bytemuck::cast_slice(&layout.objects),
            &crate::shadows::gpu_bytes(&layout.shadows, &scene.camera.view()),
            &crate::optics::gpu_bytes(&scene, &scene.camera.view()),
            &layout.draws,
        )
    }

    /// Uploads a scene's meshes, matrices, lights and materials to the device
    /// and builds its pipelines, ready to be drawn any number of times.
    pub fn prepare(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<Prepared> {
        assert_eq!(scene.objects.len(), meshes.len(), "one mesh per object");
        let fitted;
        let scene = if scene.lighting.shadow_map_auto && crate::shadows::needs_maps(scene) {
            let size = self.fit_shadow_map(scene, meshes)?;
            fitted = with_shadow_map(scene, size);
            &fitted
        } else {
            scene
        };
        // With shadows, casters draw every face into the maps: none is left
        // out on the host for the camera.
        let unculled;
        let scene = if crate::shadows::needs_maps(scene) && scene.lighting.cull_on_host {
            unculled = Scene {
                lighting: crate::scene::Lighting {
                    cull_on_host: false,
                    ..scene.lighting.clone()
                },
                ..scene.clone()
            };
            &unculled
        } else {
            scene
        };
        check_shadow_receivers(scene)?;
        let boxes = crate::mesh::boxes(meshes);
        crate::mesh::check_eye_reach(scene, &boxes, "the scene's camera")?;
        crate::optics::check(scene)?;
        let limit = self.gpu.device().max_image_side();
        let environment = crate::optics::environment_texels(scene);
        let (w, h, _) = environment;
        if w > limit || h > limit {
            return Err(Error::Usage(format!(
                "{}: the environment image is {w}x{h}; this device's images are at most \
                 {limit} a side: use a smaller image",
                scene.path.display()
            )));
        }
        let (width, height) = (scene.output.width, scene.output.height);
        if width > limit || height > limit {
            return Err(Error::input(
                scene.output.size_at.clone(),
                format!("image size {width}x{height} exceeds this device's limit of {limit} pixels a side"),
            ));
        }
        self.check_device_memory(scene, meshes)?;
        let (views, views_gpu_ms) = self.reflection_views(scene, meshes)?;

        let format = scene.output.format;
        let samples = scene.output.samples;
        let (target, on_device) = self.target_for(scene)?;
        let dither_on_host = scene.output.dither && !on_device;

        let layout_start = Instant::now();
        let Layout {
            vertices,
            indices,
            objects,
            draws,
            frame,
            shadows,
            shadow_draws,
        } = self.layout(scene, meshes, target, on_device, true);
        let bg = quantize::encode(
            scene.output.background.clamp(DVec3::ZERO, DVec3::ONE),
            scene.output.color_space,
        );
        let input = FrameInput {
            width,
            height,
            // With multisampling alpha 0 outside: the resolve averages it into
            // each pixel's coverage.
            clear: [
                bg.x as f32,
                bg.y as f32,
                bg.z as f32,
                if samples > 1 { 0.0 } else { 1.0 },
            ],
            format: target,
            samples,
            vertices: bytemuck::cast_slice(&vertices),
            indices: &indices,
            frame: bytemuck::bytes_of(&frame),
            objects: bytemuck::cast_slice(&objects),
            draws: &draws,
            shadows: &crate::shadows::gpu_bytes(&shadows, &scene.camera.view()),
            traced: &crate::optics::gpu_bytes(scene, &scene.camera.view()),
            environment,
            cube_faces: (
                views.cube_size,
                views.cube_size,
                views.cube_layers,
                bytemuck::cast_slice(&views.cube),
            ),
            planar_views: (
                views.planar_size.0,
                views.planar_size.1,
                views.planar_layers,
                bytemuck::cast_slice(&views.planar),
            ),
            shadow_layers: shadows.layers.len() as u32,
            shadow_size: shadows.size,
            shadow_draws: &shadow_draws,
        };
        Ok(Prepared {
            renderer: self.id,
            resident: {
                let resident = self.gpu.upload(&input)?;
                // Laying out and uploading; `timings` takes the pipelines out.
                self.timings.upload_ms += ms_since(layout_start);
                resident
            },
            width,
            height,
            format,
            target,
            dither: scene.output.dither,
            dither_on_host,
            alpha: scene.output.alpha,
            samples,
            background: [bg.x, bg.y, bg.z],
            backdrop: backdrop(scene),
            triangles: meshes.iter().map(Mesh::triangle_count).sum(),
            triangles_sent: draws.iter().map(|d| d.index_count as usize).sum::<usize>() / 3,
            draws: draws.len(),
            views: false,
            on_device,
            shadow_map: shadows.any().then_some(shadows.size),
            views_gpu_ms,
            boxes,
        })
    }

    /// Renders the views a scene's cube-mapped and planar reflectors look
    /// their rays up in (`optics::views`), each a frame of its own (a cube
    /// map's six faces one prepared frame seen from six cameras). Returns
    /// them packed, and their GPU time in ms.
    fn reflection_views(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<(ViewImages, f64)> {
        let mut images = ViewImages::new(scene);
        let mut gpu_ms = 0.0;
        let mut cube: Option<(Prepared, Vec<Mesh>)> = None;
        for view in crate::optics::views(scene, meshes) {
            let image = match view.kind {
                ViewKind::Face(face) => {
                    if face == 0 {
                        let m = view.meshes(meshes);
                        cube = Some((self.prepare_views(&view.scene, &m)?, m));
                    }
                    let (prepared, m) = cube.as_mut().expect("face 0 comes first");
                    if face > 0 {
                        self.set_view(prepared, &view.scene, m)?;
                    }
                    self.read(prepared, true)?
                }
                ViewKind::Mirror | ViewKind::Through => {
                    self.render_with_depth(&view.scene, &view.meshes(meshes))?
                }
            };
            gpu_ms += image.gpu_ms.unwrap_or(0.0);
            let texels = image.rgba16.as_ref().ok_or_else(|| {
                Error::Misuse("a reflection view must be read back with 16 bits a channel".into())
            })?;
            images.store(&view, texels);
        }
        Ok((images, gpu_ms))
    }

    /// What the last shadow-map fit of `quality = "auto"` measured, if any.
    pub fn shadow_fit(&self) -> Option<&ShadowFit> {
        self.shadow_fit.as_ref()
    }

    /// The smallest shadow map size (256..`shadows::AUTO_MAX_SIZE`, powers of
    /// two) whose error, estimated as twice what doubling the map changes in
    /// the frame, stays within `SHADOW_ERROR_SHARE` of the covered pixels at
    /// the scene's tolerance. Renders the frame at each size tried.
    fn fit_shadow_map(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<u32> {
        let budget = scene.lighting.tolerance * 255.0;
        let mut size = 256;
        let mut coarse = self.render_with_depth(&with_shadow_map(scene, size), meshes)?;
        let mut tried = Vec::new();
        while size < crate::shadows::AUTO_MAX_SIZE {
            let fine = self.render_with_depth(&with_shadow_map(scene, size * 2), meshes)?;
            let share = differing_share(&coarse, &fine, budget);
            tried.push((size, share));
            if 2.0 * share <= SHADOW_ERROR_SHARE {
                break;
            }
            size *= 2;
            coarse = fine;
        }
        self.shadow_fit = Some(ShadowFit {
            tried,
            chosen: size,
        });
        Ok(size)
    }
    /// Lays out a scene for the GPU: vertices and indices (with `geometry`;
    /// without, only the draws' ranges, for a new camera on a prepared
    /// scene), the objects' matrices, the draws and the frame's uniforms.
    fn layout(
        &self,
        scene: &Scene,
        meshes: &[Mesh],
        target: vk::Format,
        on_device: bool,
        geometry: bool,
    ) -> Layout {
        let format = scene.output.format;
        let samples = scene.output.samples;
        let (width, height) = (scene.output.width, scene.output.height);
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut objects = Vec::with_capacity(meshes.len());
        let mut draws = Vec::with_capacity(meshes.len());
        let (mut index_base, mut vertex_base) = (0u32, 0i32);

        let eye_lights = scene.eye_lights();
        let shadows = if has_shadows(scene) {
            crate::shadows::plan(scene, meshes)
        } else {
            crate::shadows::Plan::default()
        };
        let mut shadow_draws = Vec::new();
        let by_rays = crate::shadows::by_rays(scene);
        let shadowed = shadows.any();
        let spec_ray_values = crate::shadows::spec_values(&shadows, &scene.camera.view());
        let codes = crate::optics::codes(scene);
        let precision = self.gpu.device().centre_sampled_precision();
        for (index, (object, mesh)) in scene.objects.iter().zip(meshes).enumerate() {
            // Counted, not measured: without `geometry` nothing is laid out.
            let (first_index, base_vertex) = (index_base, vertex_base);
            vertex_base += mesh.positions.len() as i32;
            if geometry {
                vertices.extend(vertices_of(mesh));
            }
            let transforms = scene.transforms(object);
            let viewport = object.viewport_in(width, height);
            let cull_back = crate::mesh::culls_back(object, mesh);
            let mvp = &transforms.mvp;
            let kept = kept_on_host(scene, object, mesh, mvp, viewport, cull_back, precision);
            let index_count = kept.as_ref().map_or(mesh.indices.len(), Vec::len) as u32;
            match kept {
                Some(kept) => indices.extend(kept),
                None if geometry => indices.extend_from_slice(&mesh.indices),
                None => {}
            }
            index_base += index_count;
            if object.cast_shadows && !by_rays[index] && object.surface == Surface::Mesh {
                let range = (first_index, index_count, base_vertex);
                shadow_draws.extend(mapped_caster(&shadows, object, mesh, index, range));
            }
            objects.push(GpuObject::new(&transforms));
            let lights = object.light_range(scene.lights.len());
            let kinds = &scene.lights[lights.clone()];
            let general = !scene.lighting.specialize;
            let optics = object.optical();
            let draw = Draw {
                key: PipelineKey {
                    shading: object.shading,
                    interpolation: match object.surface {
                        Surface::RayCast => Interpolation::Perspective,
                        Surface::Mesh => object.interpolation,
                    },
                    specular_phong: object.model == SpecularModel::Phong,
                    local_viewer: scene.lighting.local_viewer,
                    light_count: if general { 0 } else { lights.len() as u32 },
                    cull_back,
                    format: target,
                    samples,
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
                    ray_cast_back: object.surface == Surface::RayCast
                        && !crate::mesh::sphere_bound_within_depth_range(scene, object),
                    constant_light: (!general
                        && scene.lighting.constant_lights
                        && lights.len() == 1)
                        .then(|| constant_light(&eye_lights[lights.start])),
                    floor: scene.lighting.floor,
                    orthographic: matches!(scene.camera.lens, Lens::Orthographic { .. }),
                    shadows: shadowed,
                    shadow_pcf: scene.lighting.shadow_filter
                        == crate::scene::schema::ShadowFilter::Pcf,
                    shadow_maps: !shadows.layers.is_empty(),
                    optics,
                    optics_path: if optics {
                        optics_path(general, codes[index])
                    } else {
                        vk::OpticsPath::Any
                    },
                    refracts: general || object.material.refract > 0.0,
                    spec_rays: shadows.spec.len() as u32,
                    spec_ray_values,
                    shadow_shapes: crate::shadows::shape_bits(&shadows),
                },
                first_index,
                index_count,
                vertex_offset: base_vertex,
                constants: draw_constants(object, index, &lights, shadowed, codes[index]),
                viewport,
            };
            // An unseen object (a reflector in its own cube map) only casts shadows.
            if object.visible {
                draws.push(draw);
            }
        }
        if !shadows.layers.is_empty() && geometry {
            let (first_index, vertex_offset) = (index_base, vertex_base);
            shadow_draws.extend(ray_cast_casters(
                scene,
                &by_rays,
                &shadows,
                &mut vertices,
                &mut indices,
                first_index,
                vertex_offset,
            ));
        }
        let frame = GpuFrame::new(scene.lighting.global_ambient, &eye_lights);
        Layout {
            vertices,
            indices,
            objects,
            draws,
            frame,
            shadows,
            shadow_draws,
        }
    }
}

/// `scene` with shadow maps `size` texels a side, not fitted.
fn with_shadow_map(scene: &Scene, size: u32) -> Scene {
    let mut s = scene.clone();
    s.lighting.shadow_map = size;
    s.lighting.shadow_map_auto = false;
    s
}

/// The share of the pixels either image covers where `coarse` and `fine`
/// differ by more than `budget` (0..255) in a colour channel.
fn differing_share(coarse: &RenderedImage, fine: &RenderedImage, budget: f64) -> f64 {
    let (a, b) = (coarse.coverage(), fine.coverage());
    let covered = |i: usize| a.as_ref().is_none_or(|c| c[i]) || b.as_ref().is_none_or(|c| c[i]);
    let (mut differ, mut total) = (0usize, 0usize);
    for (i, (p, q)) in coarse
        .rgba
        .chunks_exact(4)
        .zip(fine.rgba.chunks_exact(4))
        .enumerate()
    {
        if !covered(i) {
            continue;
        }
        total += 1;
        if p[..3]
            .iter()
            .zip(&q[..3])
            .any(|(x, y)| f64::from(x.abs_diff(*y)) > budget)
        {
            differ += 1;
        }
    }
    differ as f64 / total.max(1) as f64
}

/// A scene as `prepare_views` lays it out: nothing depends on the camera
/// but the matrices and the eye-space lights.
fn for_views(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.lighting.cull_on_host = false;
    s.lighting.constant_lights = false;
    s
}

/// Object `index`'s push constants: its material, lights (`lights` of the
/// frame's), whether shadows fall on it, its reflect and refract shares,
/// index of refraction and reflection method (`optics::codes`).
fn draw_constants(
    object: &crate::scene::Object,
    index: usize,
    lights: &std::ops::Range<usize>,
    shadowed: bool,
    code: f32,
) -> GpuDraw {
    let [reflect, refract, ior, _] = GpuDraw::optics_of(&object.material);
    GpuDraw {
        material: GpuMaterial::from(&object.material),
        lights: [
            lights.start as u32,
            lights.len() as u32,
            index as u32,
            u32::from(object.receive_shadows && shadowed),
        ],
        optics: [reflect, refract, ior, code],
    }
}

/// What `Renderer::layout` makes of a scene for the GPU.
struct Layout {
    vertices: Vec<Vertex>,
    indices: Vec<u32>,
    objects: Vec<GpuObject>,
    draws: Vec<Draw>,
    frame: GpuFrame,
    shadows: crate::shadows::Plan,
    shadow_draws: Vec<vk::ShadowDraw>,
}

/// A ray-cast sphere whose shadow is mapped (`shadow_method = "map"`)
/// casts the shadow of a fine sphere mesh, not of its 80-triangle bound:
/// one such mesh, appended to the frame's vertices and
/// indices (at `first_index` and `vertex_offset`) when some sphere casts.
fn ray_cast_casters(
    scene: &Scene,
    by_rays: &[bool],
    plan: &crate::shadows::Plan,
    vertices: &mut Vec<Vertex>,
    indices: &mut Vec<u32>,
    first_index: u32,
    vertex_offset: i32,
) -> Vec<vk::ShadowDraw> {
    let casters: Vec<u32> = scene
        .objects
        .iter()
        .enumerate()
        .filter(|(i, o)| o.cast_shadows && !by_rays[*i] && o.surface == Surface::RayCast)
        .map(|(i, _)| i as u32)
        .collect();
    if casters.is_empty() {
        return Vec::new();
    }
    let sphere = crate::mesh::shadow_sphere();
    vertices.extend(vertices_of(&sphere));
    indices.extend_from_slice(&sphere.indices);
    casters
        .into_iter()
        .map(|object| {
            let (centre, radius) = world_sphere(&scene.objects[object as usize], &sphere);
            vk::ShadowDraw {
                first_index,
                index_count: sphere.indices.len() as u32,
                vertex_offset,
                object,
                layers: crate::shadows::layers_seeing(plan, centre, radius),
            }
        })
        .collect()
}

/// Object `index`'s draw (its first index, index count and vertex offset
/// in `range`) into the shadow maps' layers that can see it, if the frame
/// has maps.
fn mapped_caster(
    plan: &crate::shadows::Plan,
    object: &crate::scene::Object,
    mesh: &Mesh,
    index: usize,
    (first_index, index_count, vertex_offset): (u32, u32, i32),
) -> Option<vk::ShadowDraw> {
    if plan.layers.is_empty() {
        return None;
    }
    let (centre, radius) = world_sphere(object, mesh);
    Some(vk::ShadowDraw {
        first_index,
        index_count,
        vertex_offset,
        object: index as u32,
        layers: crate::shadows::layers_seeing(plan, centre, radius),
    })
}

/// The camera is fixed once prepared, so the triangles the GPU would draw
/// nothing of (back faces it culls, and, single-sampled on a device that
/// samples at the pixel's centre with `precision` sub-pixel bits, those that
/// cover no centre) can be left out of the index buffer, their vertices
/// unshaded: the object's triangles that are kept (under `mvp` into its
/// `viewport`), or `None` where all are
/// sent (a ray-cast sphere's proxy mesh, or host culling off).
fn kept_on_host(
    scene: &Scene,
    object: &crate::scene::Object,
    mesh: &Mesh,
    mvp: &glam::DMat4,
    viewport: [u32; 4],
    cull_back: bool,
    precision: Option<u32>,
) -> Option<Vec<u32>> {
    (object.surface == Surface::Mesh && scene.lighting.cull_on_host).then(|| {
        let single = scene.output.samples == 1 && scene.lighting.coverless_on_host;
        let left_out = crate::mesh::LeftOut {
            back_faces: cull_back,
            coverless: precision.filter(|_| single),
        };
        crate::mesh::drawn(mesh, mvp, viewport, left_out)
    })
}

/// A mesh's vertices as the GPU takes them.
fn vertices_of(mesh: &Mesh) -> impl Iterator<Item = Vertex> + '_ {
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| Vertex {
            position: p.as_vec3().to_array(),
            normal: n.as_vec3().to_array(),
        })
}

/// A sphere holding an object's mesh in world space (the centre of its
/// box, the farthest vertex from it).
fn world_sphere(object: &crate::scene::Object, mesh: &Mesh) -> (DVec3, f64) {
    let world = || {
        mesh.positions
            .iter()
            .map(|p| object.transform.transform_point3(*p))
    };
    let (lo, hi) = world().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p), hi.max(p))
    });
    let centre = (lo + hi) / 2.0;
    (
        centre,
        world().map(|p| p.distance(centre)).fold(0.0, f64::max),
    )
}

/// Some light of the scene casts shadows.
fn has_shadows(scene: &Scene) -> bool {
    scene.lights.iter().any(|l| l.shadow)
}

/// An object lit per vertex (flat, Gouraud) carries the direct terms of at
/// most four shadow-casting lights to its fragments (`glsl/interface.glsl`
/// SHADOW_SLOTS); one that would receive the shadows of more is refused.
fn check_shadow_receivers(scene: &Scene) -> Result<()> {
    for (i, o) in scene.objects.iter().enumerate() {
        let casting = scene.lights[o.light_range(scene.lights.len())]
            .iter()
            .filter(|l| l.shadow)
            .count();
        if o.receive_shadows && o.shading != crate::scene::Shading::Phong && casting > 4 {
            return Err(Error::input(
                o.at.clone(),
                format!(
                    "object {}: lit per vertex, it takes the shadows of at most 4 lights, not {casting}; \
                     give it shading = \"phong\" or receive_shadows = false",
                    i + 1
                ),
            ));
        }
    }
    Ok(())
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// A light's values as a pipeline's constants: exactly the f32 the frame's
/// uniform buffer holds for it (`GpuLight`), so the image is the same.
fn constant_light(light: &crate::light::EyeLight) -> vk::ConstantLight {
    let g = GpuLight::from(light);
    let rgb = |v: [f32; 4]| [v[0], v[1], v[2]];
    let values: Vec<f32> = [
        &g.position[..],
        &rgb(g.ambient)[..],
        &rgb(g.diffuse)[..],
        &rgb(g.specular)[..],
        &g.spot[..],
        &g.attenuation[..],
    ]
    .concat();
    let [c, l, q, _] = g.attenuation;
    vk::ConstantLight {
        values: std::array::from_fn(|i| values[i].to_bits()),
        attenuated: !(l == 0.0 && q == 0.0 && c <= 1.0),
        ambient: rgb(g.ambient).iter().any(|a| *a != 0.0),
    }
}

/// A scene resident on the device (`Renderer::prepare`), to be drawn or read.
pub struct Prepared {
    /// The `Renderer::id` of the renderer that made it.
    renderer: u64,
    resident: vk::Resident,
    pub width: u32,
    pub height: u32,
    pub format: OutputFormat,
    target: vk::Format,
    dither: bool,
    dither_on_host: bool,
    /// Alpha is written: 0 where nothing was drawn.
    alpha: bool,
    samples: u32,
    /// The clear colour as stored (0..1), to take out of resolved edges.
    background: [f64; 3],
    /// `[environment] background`: each pixel's environment as stored
    /// (encoded, 0..1), laid in where nothing was drawn (`Scene::backdrop`).
    backdrop: Option<Vec<[f32; 3]>>,
    pub triangles: usize,
    /// The triangles in its draws' index ranges: those of the objects drawn
    /// (`triangles` counts every mesh), less those the host left out
    /// (`mesh::drawn`).
    pub triangles_sent: usize,
    pub draws: usize,
    /// Made by `prepare_views`: `set_view` may move its camera.
    views: bool,
    /// The target is the scene's own format (no quantising on the host).
    on_device: bool,
    /// The shadow maps' size, where the scene has maps: `set_view` keeps it.
    shadow_map: Option<u32>,
    /// Each mesh's box (`mesh::boxes`), for `set_view`'s reach check.
    boxes: Vec<Option<(DVec3, DVec3)>>,
    /// GPU time of the views cube maps and planar reflectors were rendered
    /// from, in ms (what a frame would add to redraw them).
    pub views_gpu_ms: f64,
}

/// `scene`'s backdrop as the target stores it: each pixel's environment,
/// encoded for the output's colour space.
fn backdrop(scene: &Scene) -> Option<Vec<[f32; 3]>> {
    scene.backdrop().map(|colors| {
        colors
            .iter()
            .map(|&c| {
                let e = quantize::encode(c, scene.output.color_space);
                [e.x as f32, e.y as f32, e.z as f32]
            })
            .collect()
    })
}

/// Lays `backdrop` into 16-bit RGBA `texels` where nothing was drawn: a
/// pixel of coverage `a` keeps `a` of what was drawn there (the clear
/// colour `background` the resolve mixed in taken out again) and takes
/// `1 - a` of the backdrop.
fn lay_in(texels: &mut [u8], backdrop: &[[f32; 3]], coverage: &[f64], background: [f64; 3]) {
    for ((px, b), &a) in texels.chunks_exact_mut(8).zip(backdrop).zip(coverage) {
        if a >= 1.0 {
            continue;
        }
        for c in 0..3 {
            let stored = f64::from(u16::from_le_bytes([px[2 * c], px[2 * c + 1]])) / 65535.0;
            let drawn = if a > 0.0 {
                ((stored - (1.0 - a) * background[c]) / a).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mixed = a * drawn + (1.0 - a) * f64::from(b[c]);
            let v = (mixed.clamp(0.0, 1.0) * 65535.0).round() as u16;
            px[2 * c..2 * c + 2].copy_from_slice(&v.to_le_bytes());
        }
    }
}

/// The optics path a reflecting or refracting draw's pipeline compiles in,
/// from its `optics::codes` entry (0 ray-cast, positive a cube map,
/// negative planar views); the general pipeline keeps them all.
fn optics_path(general: bool, code: f32) -> vk::OpticsPath {
    if general {
        vk::OpticsPath::Any
    } else if code > 0.0 {
        vk::OpticsPath::CubeMap
    } else if code < 0.0 {
        vk::OpticsPath::Planar
    } else {
        vk::OpticsPath::RayCast
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_optics_code_compiles_in_its_method_and_the_general_pipeline_all() {
        // `optics::codes`: 0 ray-cast, 1 + n the n-th cube map, -(1 + n) the
        // n-th planar reflector.
        assert_eq!(optics_path(false, 0.0), vk::OpticsPath::RayCast);
        assert_eq!(optics_path(false, 1.0), vk::OpticsPath::CubeMap);
        assert_eq!(optics_path(false, 3.0), vk::OpticsPath::CubeMap);
        assert_eq!(optics_path(false, -1.0), vk::OpticsPath::Planar);
        assert_eq!(optics_path(false, -2.0), vk::OpticsPath::Planar);
        for code in [0.0, 2.0, -2.0] {
            assert_eq!(optics_path(true, code), vk::OpticsPath::Any);
        }
    }
}
