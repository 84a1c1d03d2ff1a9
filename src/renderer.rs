//! Turns a scene and its meshes into one GPU frame: f32 vertex data, the
//! frame's eye-space lights, each object's matrices (computed in f64), and
//! one draw per object with its material as push constants.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4, DVec3};

use crate::error::{Error, Result};
use crate::light::{GpuFrame, GpuLight};
use crate::material::{GpuDraw, GpuMaterial};
use crate::mesh::Mesh;
use crate::optics::{ViewImages, ViewKind};
use crate::plan::{Caster, CheckedCamera, FormatSupport, FramePlan, Limits, ObjectPlan};
use crate::quantize;
use crate::rendered::RenderedImage;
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
    /// What a frame plan needs to know of the device.
    limits: Limits,
}

/// How `quality = "auto"` chose a shadow map size by measuring
/// (`Renderer::plan`): each size tried, with the share of covered pixels
/// on which the frame at that size and at twice it differ by more than the
/// tolerance.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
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

/// The next `Renderer::id`.
static NEXT_RENDERER: AtomicU64 = AtomicU64::new(0);

impl Renderer {
    pub fn new(options: &RendererOptions) -> Result<Renderer> {
        let start = Instant::now();
        let instance = vk::Instance::new(options.validation)?;
        let devices = vk::enumerate(&instance)?;
        let info = vk::choose(&devices, options.device.as_deref())?;
        let instance_ms = ms_since(start);
        Self::on_device(vk::Device::new(instance, info)?, options, instance_ms)
    }

    /// A renderer on a logical device made by `new` or `for_window`.
    fn on_device(
        device: Arc<vk::Device>,
        options: &RendererOptions,
        instance_ms: f64,
    ) -> Result<Renderer> {
        let start = Instant::now();
        let log = device.instance.log();
        let gpu = Gpu::new(device, options.resolve)?;
        let limits = limits_of(gpu.device());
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
            limits,
        })
    }

    /// A renderer whose device can present to `window`, and a presenter
    /// with a swapchain of `size` pixels on it. The instance gets the
    /// window system's surface extensions and the device `VK_KHR_swapchain`;
    /// a device whose graphics queue cannot present to the window is passed
    /// over, with that reason. The presenter must be dropped before the
    /// window (it holds the window's surface). `grabbable`: its images can
    /// be read back as presented (`Presenter::present`'s grab, for tests).
    pub fn for_window(
        options: &RendererOptions,
        window: &(impl raw_window_handle::HasDisplayHandle + raw_window_handle::HasWindowHandle),
        size: (u32, u32),
        mode: vk::present::PresentMode,
        grabbable: bool,
    ) -> Result<(Renderer, vk::present::Presenter)> {
        let handle_error = |e: raw_window_handle::HandleError| {
            Error::NoDevice(format!("the window has no handle for Vulkan: {e}"))
        };
        let display = window.display_handle().map_err(handle_error)?.as_raw();
        let raw_window = window.window_handle().map_err(handle_error)?.as_raw();
        let start = Instant::now();
        let extensions = vk::present::surface_extensions(display)?;
        let instance = vk::Instance::with_extensions(options.validation, &extensions)?;
        let surface = vk::present::Surface::new(&instance, display, raw_window)?;
        let mut devices = vk::enumerate(&instance)?;
        for d in &mut devices {
            if let Some(why) = surface.unsuitable(d) {
                d.unsuitable.push(why);
            }
        }
        let info = vk::choose(&devices, options.device.as_deref())?;
        let instance_ms = ms_since(start);
        let swapchain = [ash::khr::swapchain::NAME.as_ptr()];
        let device = vk::Device::with_extensions(instance, info, &swapchain)?;
        let renderer = Self::on_device(device, options, instance_ms)?;
        let presenter =
            vk::present::Presenter::new(renderer.gpu.device(), surface, size, mode, grabbable)?;
        Ok((renderer, presenter))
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

    /// What a frame plan needs to know of this renderer's device.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Makes an API mistake on purpose (for the tests of the validation net).
    #[doc(hidden)]
    #[cfg(feature = "fault-injection")]
    pub fn inject_fault(&mut self, fault: vk::Fault) -> Result<()> {
        self.gpu.inject_fault(fault)
    }

    /// Renders `scene`, whose objects' meshes are `meshes` (from `mesh::build_all`).
    pub fn render(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<RenderedImage> {
        let plan = self.plan(scene, meshes)?;
        self.render_plan(plan, meshes, false)
    }

    /// Like `render`, and also reads back the depth buffer (for coverage).
    pub fn render_with_depth(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<RenderedImage> {
        let plan = self.plan(scene, meshes)?;
        self.render_plan(plan, meshes, true)
    }

    /// Prepares a plan (`plan`) and reads it back (with depth, if asked).
    pub fn render_plan(
        &mut self,
        plan: FramePlan,
        meshes: &[Mesh],
        read_depth: bool,
    ) -> Result<RenderedImage> {
        let prepared = self.prepare_plan(plan, meshes)?;
        self.read(&prepared, read_depth)
    }

    /// Plans `scene` for this device (`plan::plan`), its shadow maps sized
    /// by measuring where `quality = "auto"` asks (`fit_shadow_map`).
    pub fn plan(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<FramePlan> {
        let plan = crate::plan::plan(scene, meshes, &self.limits)?;
        self.settle(plan, meshes)
    }

    /// `plan` for a scene to be seen from several cameras
    /// (`plan::plan_views`, `set_view`).
    pub fn plan_views(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<FramePlan> {
        let plan = crate::plan::plan_views(scene, meshes, &self.limits)?;
        self.settle(plan, meshes)
    }

    /// A plan whose shadow maps are to be fitted, planned again at the size
    /// the fit measures; any other as it is.
    fn settle(&mut self, plan: FramePlan, meshes: &[Mesh]) -> Result<FramePlan> {
        if !plan.fit_shadow_map {
            return Ok(plan);
        }
        let size = self.fit_shadow_map(&plan, meshes)?;
        let mut fitted = plan.with_shadow_map(size, meshes, &self.limits)?;
        fitted.shadow_map_fitted = true;
        Ok(fitted)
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
        let plan = self.plan_views(scene, meshes)?;
        self.prepare_plan(plan, meshes)
    }

    /// Moves a frame made by `prepare_views` to `camera` (checked by its
    /// plan, `Prepared::plan`): the plan re-plans what depends on the
    /// camera, and its matrices and eye-space lights are written in place;
    /// nothing is uploaded again.
    pub fn set_view(&mut self, p: &mut Prepared, camera: &CheckedCamera) -> Result<()> {
        self.check_owner(p)?;
        p.plan.move_to(camera)?;
        // The backdrop follows the camera.
        if p.backdrop.is_some() {
            p.backdrop = backdrop(&p.plan.scene);
        }
        let layout = self.layout(&p.plan, &p.spans, None);
        let view = p.plan.scene.camera.view();
        self.gpu.set_view(
            &mut p.resident,
            bytemuck::bytes_of(&layout.frame),
            bytemuck::cast_slice(&layout.objects),
            &crate::shadows::gpu_bytes(&p.plan.shadows, &view),
            &crate::optics::gpu_bytes(&p.plan.scene, &view),
            &layout.draws,
        )
    }

    /// Uploads a scene's meshes, matrices, lights and materials to the device
    /// and builds its pipelines, ready to be drawn any number of times.
    pub fn prepare(&mut self, scene: &Scene, meshes: &[Mesh]) -> Result<Prepared> {
        let plan = self.plan(scene, meshes)?;
        self.prepare_plan(plan, meshes)
    }

    /// Executes a plan: renders the reflection views it lists, lays out and
    /// uploads what it draws, and builds its pipelines. Takes no decision.
    pub fn prepare_plan(&mut self, mut plan: FramePlan, meshes: &[Mesh]) -> Result<Prepared> {
        assert_eq!(plan.objects.len(), meshes.len(), "one mesh per object");
        if plan.fit_shadow_map {
            return Err(Error::Misuse(
                "this plan's shadow maps are still to be fitted: plan it with Renderer::plan"
                    .into(),
            ));
        }
        let views = std::mem::take(&mut plan.views);
        let (images, views_gpu_ms) = self.reflection_views(&plan, &views, meshes)?;
        let scene = &plan.scene;
        let (format, samples) = (scene.output.format, scene.output.samples);
        let (width, height) = (scene.output.width, scene.output.height);
        let target = vk_format(plan.target);

        let layout_start = Instant::now();
        let (vertices, indices, spans, sphere) = geometry(&plan, meshes);
        let Layout {
            objects,
            draws,
            frame,
            shadow_draws,
        } = self.layout(&plan, &spans, sphere);
        let bg = quantize::encode(
            scene.output.background.clamp(DVec3::ZERO, DVec3::ONE),
            scene.output.color_space,
        );
        let view = scene.camera.view();
        // Colour textures are decoded from sRGB where lighting is linear
        // light (`crate::texture`).
        let srgb = scene.output.color_space == ColorSpace::Srgb;
        let mips: Vec<crate::texture::Mips> = plan
            .textures
            .iter()
            .map(|t| crate::texture::Mips::build(t, srgb))
            .collect();
        let material_textures: Vec<vk::MaterialTextureData> = plan
            .textures
            .iter()
            .zip(&mips)
            .map(|(t, m)| vk::MaterialTextureData {
                levels: &m.levels,
                srgb,
                sampler: t.sampler,
                anisotropy: scene.lighting.anisotropy as f32,
            })
            .collect();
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
            shadows: &crate::shadows::gpu_bytes(&plan.shadows, &view),
            traced: &crate::optics::gpu_bytes(scene, &view),
            environment: crate::optics::environment_texels(scene),
            cube_faces: (
                images.cube_size,
                images.cube_size,
                images.cube_layers,
                bytemuck::cast_slice(&images.cube),
            ),
            planar_views: (
                images.planar_size.0,
                images.planar_size.1,
                images.planar_layers,
                bytemuck::cast_slice(&images.planar),
            ),
            shadow_layers: plan.shadows.layers.len() as u32,
            shadow_size: plan.shadows.size,
            shadow_draws: &shadow_draws,
            material_textures: &material_textures,
            material_sets: &material_sets(&plan),
        };
        let resident = self.gpu.upload(&input)?;
        // Laying out and uploading; `timings` takes the pipelines out.
        self.timings.upload_ms += ms_since(layout_start);
        Ok(Prepared {
            renderer: self.id,
            resident,
            width,
            height,
            format,
            target,
            dither: scene.output.dither,
            dither_on_host: scene.output.dither && !plan.on_device,
            alpha: scene.output.alpha,
            samples,
            background: [bg.x, bg.y, bg.z],
            backdrop: backdrop(scene),
            triangles: meshes.iter().map(Mesh::triangle_count).sum(),
            triangles_sent: draws.iter().map(|d| d.index_count as usize).sum::<usize>() / 3,
            draws: draws.len(),
            views_gpu_ms,
            plan,
            spans,
        })
    }

    /// Renders the views a scene's cube-mapped and planar reflectors look
    /// their rays up in (the plan's `views`), each a frame of its own (a
    /// cube map's six faces one prepared frame seen from six cameras).
    /// Returns them packed, and their GPU time in ms.
    fn reflection_views(
        &mut self,
        plan: &FramePlan,
        views: &[crate::optics::View],
        meshes: &[Mesh],
    ) -> Result<(ViewImages, f64)> {
        let methods: Vec<_> = plan.objects.iter().map(|o| o.optics).collect();
        let mut images = ViewImages::new(&plan.scene, &methods);
        let mut gpu_ms = 0.0;
        let mut cube: Option<(Prepared, Vec<Mesh>)> = None;
        for view in views {
            let image = match view.kind {
                ViewKind::Face(face) => {
                    if face == 0 {
                        let m = view.meshes(meshes);
                        cube = Some((self.prepare_views(&view.scene, &m)?, m));
                    }
                    let (prepared, _) = cube.as_mut().expect("face 0 comes first");
                    if face > 0 {
                        let camera = prepared
                            .plan
                            .check_camera(&view.scene.camera, "this view's camera")?;
                        self.set_view(prepared, &camera)?;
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
            images.store(view, texels);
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
    /// the scene's tolerance. Renders the plan at each size tried.
    fn fit_shadow_map(&mut self, plan: &FramePlan, meshes: &[Mesh]) -> Result<u32> {
        let budget = plan.scene.lighting.tolerance * 255.0;
        let at = |r: &mut Renderer, size: u32| -> Result<RenderedImage> {
            let sized = plan.with_shadow_map(size, meshes, &r.limits)?;
            r.render_plan(sized, meshes, true)
        };
        let mut size = crate::shadows::AUTO_MIN_SIZE;
        let mut coarse = at(self, size)?;
        let mut tried = Vec::new();
        while size < crate::shadows::AUTO_MAX_SIZE {
            let fine = at(self, size * 2)?;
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

    /// Lays out a plan's draws for the GPU, its objects' geometry at
    /// `ranges` (`geometry`) and the shadow sphere's at `sphere`: the
    /// objects' matrices, the draws, the casters' draws into the shadow maps
    /// and the frame's uniforms.
    fn layout(&self, plan: &FramePlan, ranges: &[Span], sphere: Option<Span>) -> Layout {
        let scene = &plan.scene;
        let (width, height) = (scene.output.width, scene.output.height);
        let mut objects = Vec::with_capacity(plan.objects.len());
        let mut draws = Vec::with_capacity(plan.objects.len());
        let mut shadow_draws = Vec::new();
        let frame_key = frame_key(plan, vk_format(plan.target));
        // Each draw's set of texture maps, numbered as they are uploaded.
        let sets = material_sets(plan);
        for (index, ((p, object), span)) in plan
            .objects
            .iter()
            .zip(&scene.objects)
            .zip(ranges)
            .enumerate()
        {
            objects.push(GpuObject::new(&plan.view.transforms[index]));
            let caster = match (p.caster, sphere) {
                (Caster::Map { layers }, _) => Some((*span, layers)),
                (Caster::MappedSphere { layers }, Some(sphere)) => Some((sphere, layers)),
                _ => None,
            };
            if let Some((s, layers)) = caster {
                shadow_draws.push(vk::ShadowDraw {
                    first_index: s.first_index,
                    index_count: s.index_count,
                    vertex_offset: s.vertex_offset,
                    object: index as u32,
                    layers,
                });
            }
            if p.visible {
                draws.push(Draw {
                    key: object_key(plan, index, &frame_key),
                    first_index: span.first_index,
                    index_count: span.index_count,
                    vertex_offset: span.vertex_offset,
                    constants: draw_constants(object, p, index),
                    viewport: object.viewport_in(width, height),
                    texture: sets
                        .iter()
                        .position(|m| *m == p.textures.map(|t| t.map(|t| t as usize)))
                        .unwrap_or(0) as u32,
                });
            }
        }
        // Mesh casters first, then the ray-cast spheres', as they were drawn.
        shadow_draws.sort_by_key(|d| d.first_index == sphere.map_or(u32::MAX, |s| s.first_index));
        let frame = GpuFrame::new(scene.lighting.global_ambient, &plan.view.eye_lights);
        Layout {
            objects,
            draws,
            frame,
            shadow_draws,
        }
    }
}

/// An object's index range and vertex offset in the frame's buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Span {
    first_index: u32,
    index_count: u32,
    vertex_offset: i32,
}

/// A plan's vertices and indices: each object's mesh (less the triangles
/// the plan leaves out on the host for the camera), then, where a ray-cast
/// sphere's shadow is mapped, the sphere mesh it casts with.
fn geometry(plan: &FramePlan, meshes: &[Mesh]) -> (Vec<Vertex>, Vec<u32>, Vec<Span>, Option<Span>) {
    let (width, height) = (plan.scene.output.width, plan.scene.output.height);
    let (mut vertices, mut indices) = (Vec::new(), Vec::new());
    let mut spans = Vec::with_capacity(meshes.len());
    for (index, ((p, object), mesh)) in plan
        .objects
        .iter()
        .zip(&plan.scene.objects)
        .zip(meshes)
        .enumerate()
    {
        let first_index = indices.len() as u32;
        let vertex_offset = vertices.len() as i32;
        vertices.extend(vertices_of(mesh));
        match p.left_out {
            Some(l) => {
                let mvp = &plan.view.transforms[index].mvp;
                let viewport = object.viewport_in(width, height);
                indices.extend(crate::mesh::drawn(mesh, mvp, viewport, l));
            }
            None => indices.extend_from_slice(&mesh.indices),
        }
        spans.push(Span {
            first_index,
            index_count: indices.len() as u32 - first_index,
            vertex_offset,
        });
    }
    let casts_sphere = plan
        .objects
        .iter()
        .any(|o| matches!(o.caster, Caster::MappedSphere { .. }));
    let sphere = casts_sphere.then(|| {
        let mesh = crate::mesh::shadow_sphere();
        let span = Span {
            first_index: indices.len() as u32,
            index_count: mesh.indices.len() as u32,
            vertex_offset: vertices.len() as i32,
        };
        vertices.extend(vertices_of(mesh));
        indices.extend_from_slice(&mesh.indices);
        span
    });
    (vertices, indices, spans, sphere)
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

/// The pipeline key's fields a frame sets alike for every draw.
fn frame_key(plan: &FramePlan, target: vk::Format) -> PipelineKey {
    let scene = &plan.scene;
    let shadows = &plan.shadows;
    PipelineKey {
        shading: crate::scene::Shading::Phong,
        interpolation: Interpolation::Perspective,
        specular_phong: false,
        local_viewer: scene.lighting.local_viewer,
        light_count: 0,
        cull_back: false,
        format: target,
        samples: scene.output.samples,
        encode_srgb: scene.output.color_space == ColorSpace::Srgb,
        dither: scene.output.dither && plan.on_device,
        levels: scene.output.format.levels(),
        general: true,
        any_positional: true,
        any_spot: true,
        first_light: 0,
        ray_cast: false,
        ray_cast_back: false,
        constant_light: None,
        floor: scene.lighting.floor,
        orthographic: crate::plan::orthographic(scene),
        shadows: shadows.any(),
        shadow_pcf: crate::plan::pcf(scene),
        shadow_maps: !shadows.layers.is_empty(),
        optics: false,
        optics_path: vk::OpticsPath::Any,
        refracts: true,
        spec_rays: shadows.spec.len() as u32,
        spec_ray_values: crate::shadows::spec_values(shadows, &scene.camera.view()),
        shadow_shapes: crate::shadows::shape_bits(shadows),
        textured: false,
        vertex_colors: false,
        specular_mapped: false,
        emission_mapped: false,
    }
}

/// Object `index`'s pipeline key: the frame's, with its plan's decisions.
fn object_key(plan: &FramePlan, index: usize, frame: &PipelineKey) -> PipelineKey {
    let p = &plan.objects[index];
    let general = !p.specialized;
    let (any_positional, any_spot) = crate::plan::light_kinds(&plan.scene, &p.lights);
    PipelineKey {
        shading: p.shading,
        interpolation: p.interpolation,
        specular_phong: p.model == SpecularModel::Phong,
        light_count: if general { 0 } else { p.lights.len() as u32 },
        cull_back: p.cull_back,
        general,
        any_positional: general || any_positional,
        any_spot: general || any_spot,
        first_light: if general { 0 } else { p.lights.start as u32 },
        ray_cast: p.surface == Surface::RayCast,
        ray_cast_back: plan.view.ray_cast_back[index],
        constant_light: p
            .constant_light
            .then(|| constant_light(&plan.view.eye_lights[p.lights.start])),
        optics: p.optics.is_some(),
        optics_path: if p.optics.is_some() {
            optics_path(general, p.optics_code)
        } else {
            vk::OpticsPath::Any
        },
        refracts: p.refracts,
        textured: p.textures[0].is_some(),
        vertex_colors: p.vertex_colors,
        specular_mapped: p.textures[1].is_some(),
        emission_mapped: p.textures[2].is_some(),
        ..*frame
    }
}

/// What a plan needs of `device`.
fn limits_of(device: &vk::Device) -> Limits {
    let formats = OutputFormat::ALL.map(|f| {
        let format = vk_format(f);
        FormatSupport {
            renders: device.supports_color_target(format),
            samples: [1, 2, 4, 8]
                .into_iter()
                .filter(|&n| device.supports_samples(format, n))
                .fold(0, |mask, n| mask | n),
        }
    });
    Limits {
        max_image_side: device.max_image_side(),
        max_image_layers: device.max_image_layers(),
        device_local_bytes: device.device_local_bytes(),
        centre_sampled_precision: device.centre_sampled_precision(),
        formats,
    }
}

/// Object `index`'s push constants: its material, lights, whether shadows
/// fall on it, its reflect and refract shares, index of refraction and
/// reflection method (`optics::codes_of`), as its plan says.
fn draw_constants(object: &crate::scene::Object, p: &ObjectPlan, index: usize) -> GpuDraw {
    let [reflect, refract, ior, _] = GpuDraw::optics_of(&object.material);
    let mut material = object.material;
    if p.vertex_colors {
        // The vertex colour is the ambient and diffuse: the shaders
        // multiply these by it (`glsl/lighting.glsl` modulation).
        (material.ambient, material.diffuse) = (DVec3::ONE, DVec3::ONE);
    }
    GpuDraw {
        material: GpuMaterial::from(&material),
        lights: [
            p.lights.start as u32,
            p.lights.len() as u32,
            index as u32,
            u32::from(p.receives_shadows),
        ],
        optics: [reflect, refract, ior, p.optics_code],
    }
}

/// The sets of texture maps a plan's objects are drawn with, each once
/// (each map's index in `FramePlan::textures`), the first none at all
/// (what a draw with vertex colours only binds).
fn material_sets(plan: &FramePlan) -> Vec<[Option<usize>; 3]> {
    let mut sets = vec![[None; 3]];
    for p in &plan.objects {
        let m = p.textures.map(|t| t.map(|t| t as usize));
        if !sets.contains(&m) {
            sets.push(m);
        }
    }
    sets
}

/// What `Renderer::layout` makes of a plan for the GPU.
struct Layout {
    objects: Vec<GpuObject>,
    draws: Vec<Draw>,
    frame: GpuFrame,
    shadow_draws: Vec<vk::ShadowDraw>,
}

/// A mesh's vertices as the GPU takes them.
fn vertices_of(mesh: &Mesh) -> impl Iterator<Item = Vertex> + '_ {
    const _: () = assert!(std::mem::size_of::<Vertex>() as u64 == crate::mesh::GPU_VERTEX_BYTES);
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .enumerate()
        .map(|(v, (p, n))| {
            let uv = mesh.uvs.get(v).copied().unwrap_or_default();
            let c = mesh.colors.get(v).copied().unwrap_or(DVec3::ONE);
            // The mesh's colours are quantised already: this is exact.
            let byte = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
            Vertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
                uv: uv.as_vec2().to_array(),
                color: [byte(c.x), byte(c.y), byte(c.z), 255],
            }
        })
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
    /// GPU time of the views cube maps and planar reflectors were rendered
    /// from, in ms (what a frame would add to redraw them).
    pub views_gpu_ms: f64,
    /// The plan it executes (its views rendered and let go).
    plan: FramePlan,
    /// Each object's index range and vertex offset, for `set_view`.
    spans: Vec<Span>,
}

impl Prepared {
    /// The plan this frame executes: `check_camera` on it gives the cameras
    /// `Renderer::set_view` takes.
    pub fn plan(&self) -> &FramePlan {
        &self.plan
    }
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
/// from its `optics::codes_of` entry (0 ray-cast, positive a cube map,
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
        // `optics::codes_of`: 0 ray-cast, 1 + n the n-th cube map, -(1 + n) the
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
