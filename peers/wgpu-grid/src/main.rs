//! A minimal wgpu program that draws issue 13's frames: the peer shadelab's
//! speed is measured against, on the same driver, in the same run.
//!
//! It does what a small hand-written renderer of one scene would: one
//! instanced, indexed draw of the OBJ sphere with back faces culled, and
//! shaders that evaluate exactly this scene's lighting (one point light, its
//! values constant, no attenuation, no emission, no light ambient), per
//! vertex (Gouraud) or per fragment (Phong), Blinn-Phong specular.
//!
//! `wgpu-grid FRAME.json --frames N --warmup W` prints one JSON line with the
//! median wall time of a frame (submit to idle, no readback, as `shadelab
//! bench` times it). `--png OUT.png` writes the last frame, to compare with
//! shadelab's image. FRAME.json is written by shadelab's obj_grid bench
//! (`WRITE_FRAMES=DIR cargo bench --bench obj_grid`).

use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use serde::Deserialize;
use wgpu::util::DeviceExt as _;

#[derive(Deserialize)]
struct Frame {
    /// The OBJ file: `v`, `vn` and `f a//a b//b c//c` lines.
    mesh: String,
    width: u32,
    height: u32,
    /// "gouraud", "phong", or "floor" (the same triangles, one constant
    /// colour: the cost floor, as `shadelab bench --floor` draws it).
    shading: String,
    /// The orthographic view's height in world units; the camera looks down
    /// -z from `eye`.
    view_height: f32,
    eye: [f32; 3],
    near: f32,
    far: f32,
    light_position: [f32; 3],
    global_ambient: [f32; 3],
    objects: Vec<Object>,
}

#[derive(Deserialize)]
struct Object {
    translate: [f32; 3],
    ambient: [f32; 3],
    diffuse: [f32; 3],
    specular: [f32; 3],
    exponent: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Instance {
    translate: [f32; 4],
    ambient: [f32; 4], // already times the global ambient
    diffuse: [f32; 4],
    specular: [f32; 4], // w: the exponent
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    /// x, y: 2 / view width and height; z, w: depth scale and offset.
    projection: [f32; 4],
    eye: [f32; 4],
    light: [f32; 4], // eye space
}

const SHADER: &str = r#"
struct Uniforms { projection: vec4f, eye: vec4f, light: vec4f };
@group(0) @binding(0) var<uniform> u: Uniforms;

struct In {
    @location(0) position: vec3f, @location(1) normal: vec3f,
    @location(2) translate: vec4f, @location(3) ambient: vec4f,
    @location(4) diffuse: vec4f, @location(5) specular: vec4f,
};
struct Out {
    @builtin(position) clip: vec4f,
    @location(0) color: vec3f,
    @location(1) eye_position: vec3f,
    @location(2) normal: vec3f,
    @location(3) @interpolate(flat) ambient: vec3f,
    @location(4) @interpolate(flat) diffuse: vec3f,
    @location(5) @interpolate(flat) specular: vec4f,
};

fn lit(p: vec3f, n_in: vec3f, ambient: vec3f, diffuse: vec3f, specular: vec4f) -> vec3f {
    let n = normalize(n_in);
    let l = normalize(u.light.xyz - p);
    let v = normalize(-p);
    let n_dot_l = dot(n, l);
    var c = ambient + max(n_dot_l, 0.0) * diffuse;
    if (n_dot_l > 0.0) {
        let h = normalize(l + v);
        c += pow(max(dot(n, h), 0.0), specular.w) * specular.xyz;
    }
    return c;
}

fn transform(i: In) -> Out {
    var o: Out;
    let p = i.position + i.translate.xyz - u.eye.xyz; // eye space: the view is a translation
    o.clip = vec4f(p.x * u.projection.x, p.y * u.projection.y, p.z * u.projection.z + u.projection.w, 1.0);
    o.eye_position = p;
    o.normal = i.normal;
    o.ambient = i.ambient.xyz;
    o.diffuse = i.diffuse.xyz;
    o.specular = i.specular;
    return o;
}

@vertex fn vs_gouraud(i: In) -> Out {
    var o = transform(i);
    // Clamped per vertex, as legacy OpenGL (and shadelab) clamp a vertex colour.
    o.color = clamp(lit(o.eye_position, i.normal, i.ambient.xyz, i.diffuse.xyz, i.specular), vec3f(0.0), vec3f(1.0));
    return o;
}
@fragment fn fs_gouraud(o: Out) -> @location(0) vec4f { return vec4f(o.color, 1.0); }

@vertex fn vs_phong(i: In) -> Out { return transform(i); }
@fragment fn fs_phong(o: Out) -> @location(0) vec4f {
    return vec4f(lit(o.eye_position, o.normal, o.ambient, o.diffuse, o.specular), 1.0);
}

// The floor: the same triangles transformed, one constant colour, unlit.
@vertex fn vs_floor(i: In) -> @builtin(position) vec4f { return transform(i).clip; }
@fragment fn fs_floor() -> @location(0) vec4f { return vec4f(1.0); }
"#;

fn read_obj(path: &str) -> (Vec<Vertex>, Vec<u32>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    let numbers = |rest: &str| -> [f32; 3] {
        let v: Vec<f32> = rest
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        [v[0], v[1], v[2]]
    };
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("v ") {
            positions.push(numbers(rest));
        } else if let Some(rest) = line.strip_prefix("vn ") {
            normals.push(numbers(rest));
        } else if let Some(rest) = line.strip_prefix("f ") {
            for corner in rest.split_whitespace() {
                let (v, n) = corner.split_once("//").expect("f a//a corners");
                assert_eq!(v, n, "one index for position and normal");
                indices.push(v.parse::<u32>().unwrap() - 1);
            }
        }
    }
    assert_eq!(positions.len(), normals.len());
    let vertices = positions
        .into_iter()
        .zip(normals)
        .map(|(position, normal)| Vertex { position, normal })
        .collect();
    (vertices, indices)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: wgpu-grid FRAME.json [--frames N] [--warmup W] [--png OUT]");
    let (mut frames, mut warmup, mut png) = (20usize, 3usize, None);
    while let Some(flag) = args.next() {
        let value = args.next().expect("a value after each option");
        match flag.as_str() {
            "--frames" => frames = value.parse().unwrap(),
            "--warmup" => warmup = value.parse().unwrap(),
            "--png" => png = Some(value),
            _ => panic!("unknown option {flag}"),
        }
    }
    let frame: Frame = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let (vertices, indices) = read_obj(&frame.mesh);

    let instance = wgpu::Instance::new(&wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN,
        ..Default::default()
    });
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .expect("a Vulkan adapter");
    let (device, queue) =
        pollster::block_on(adapter.request_device(&Default::default(), None)).unwrap();

    let (w, h) = (frame.width, frame.height);
    let aspect = w as f32 / h as f32;
    let uniforms = Uniforms {
        projection: [
            2.0 / (frame.view_height * aspect),
            2.0 / frame.view_height,
            -1.0 / (frame.far - frame.near),
            -frame.near / (frame.far - frame.near),
        ],
        eye: [frame.eye[0], frame.eye[1], frame.eye[2], 0.0],
        light: [
            frame.light_position[0] - frame.eye[0],
            frame.light_position[1] - frame.eye[1],
            frame.light_position[2] - frame.eye[2],
            1.0,
        ],
    };
    let g = frame.global_ambient;
    let instances: Vec<Instance> = frame
        .objects
        .iter()
        .map(|o| Instance {
            translate: [o.translate[0], o.translate[1], o.translate[2], 0.0],
            ambient: [
                o.ambient[0] * g[0],
                o.ambient[1] * g[1],
                o.ambient[2] * g[2],
                0.0,
            ],
            diffuse: [o.diffuse[0], o.diffuse[1], o.diffuse[2], 0.0],
            specular: [o.specular[0], o.specular[1], o.specular[2], o.exponent],
        })
        .collect();
    let buffer = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents,
            usage,
        })
    };
    let vertex_buffer = buffer(bytemuck::cast_slice(&vertices), wgpu::BufferUsages::VERTEX);
    let instance_buffer = buffer(bytemuck::cast_slice(&instances), wgpu::BufferUsages::VERTEX);
    let index_buffer = buffer(bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX);
    let uniform_buffer = buffer(bytemuck::bytes_of(&uniforms), wgpu::BufferUsages::UNIFORM);

    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &bind_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform_buffer.as_entire_binding(),
        }],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[&bind_layout],
        push_constant_ranges: &[],
    });
    let (vs, fs) = match frame.shading.as_str() {
        "gouraud" => ("vs_gouraud", "fs_gouraud"),
        "phong" => ("vs_phong", "fs_phong"),
        "floor" => ("vs_floor", "fs_floor"),
        other => panic!("shading {other}: gouraud, phong or floor"),
    };
    let color_format = wgpu::TextureFormat::Rgba8Unorm;
    let depth_format = wgpu::TextureFormat::Depth32Float;
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[
                wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
                },
                wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Instance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4],
                },
            ],
        },
        fragment: Some(wgpu::FragmentState {
            module: &shader,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &[Some(color_format.into())],
        }),
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: depth_format,
            depth_write_enabled: true,
            depth_compare: wgpu::CompareFunction::Less,
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        multiview: None,
        cache: None,
    });
    let texture = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = texture(
        color_format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth = texture(depth_format, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let (color_view, depth_view) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );

    let draw = || {
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: None,
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.set_vertex_buffer(0, vertex_buffer.slice(..));
            pass.set_vertex_buffer(1, instance_buffer.slice(..));
            pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..indices.len() as u32, 0, 0..instances.len() as u32);
        }
        queue.submit([encoder.finish()]);
        device.poll(wgpu::Maintain::Wait);
    };
    for _ in 0..warmup {
        draw();
    }
    let mut wall: Vec<f64> = (0..frames.max(1))
        .map(|_| {
            let t = Instant::now();
            draw();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    wall.sort_by(f64::total_cmp);
    let median = wall[wall.len() / 2];
    println!(
        "{{\"peer\": \"wgpu\", \"adapter\": {:?}, \"triangles\": {}, \"frames\": {}, \"wall_ms_median\": {median:.3}}}",
        adapter.get_info().name,
        indices.len() / 3 * instances.len(),
        wall.len()
    );
    if let Some(out) = png {
        write_png(&device, &queue, &color, w, h, &out);
    }
}

/// Copies the colour target back and writes it as an RGBA8 PNG.
fn write_png(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    color: &wgpu::Texture,
    w: u32,
    h: u32,
    out: &str,
) {
    let row = (w * 4).div_ceil(256) * 256;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        color.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        color.size(),
    );
    queue.submit([encoder.finish()]);
    readback
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::Maintain::Wait);
    let data = readback.slice(..).get_mapped_range();
    let mut pixels = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        let start = (y * row) as usize;
        pixels.extend_from_slice(&data[start..start + (w * 4) as usize]);
    }
    image::save_buffer(out, &pixels, w, h, image::ExtendedColorType::Rgba8).unwrap();
}
