// Reflection and refraction (src/optics.rs), one bounce, as
// src/reference/optics.rs and the analytic reference have them:
//   colour = (1 - reflect - refract) lit + reflect R + refract T,
// R and T the nearest other object's lit colour where the mirror or the
// refracted ray (Snell in, through the solid, out; total internal
// reflection reflects inside) meets it, seen along the ray, or the
// environment. Three methods find it: rays cast against the exact shapes
// (every object a built-in sphere or plane; a plane is a thin sheet: a ray
// leaves it as it came), a cube map of six views from the object's centre,
// or a plane's views from the mirrored camera and through it.

#if !defined(TRACED)
// Without reflection and refraction compiled in (build.rs's variants
// without TRACED): none of their code for the driver to compile.
vec3 with_optics(vec3 lit, vec3 P, vec3 N, vec3 I) {
    return lit;
}
#else
// The draw reflects or refracts (the rest compile this out).
layout(constant_id = 42) const bool OPTICS = false;
// How its rays find what they see (src/vk/pipeline.rs OpticsPath): 1 rays
// cast against the shapes, 2 its cube map, 3 its planar views, or 0 the
// method its draw names (the general pipeline); the others compile out.
layout(constant_id = 44) const int OPTICS_PATH = 0;
// It refracts (the refracted ray compiles out where it does not).
layout(constant_id = 45) const bool REFRACTS = true;

#define MAX_TRACED 64
#define MAX_INTERNAL 8

struct Traced {
    mat4 eye_to_object;
    vec4 ambient;  // w: the specular exponent
    vec4 diffuse;  // w: shape (0 sphere, 1 plane, 2 any other mesh)
    vec4 specular; // w: 1 for the Phong specular model, 0 Blinn-Phong
    vec4 emission; // w: 1 if shadows fall on it
    uvec4 lights;  // x: first light, y: light count, z: its viewport's group
};

layout(std140, set = 0, binding = 4) uniform TracedObjects {
    vec4 environment;    // rgb; w: the object count
    uvec4 environment_image; // width, height, 1 if there is one
    Traced traced[MAX_TRACED];
} world;

// The environment image (src/scene/mod.rs EnvironmentImage), read texel by
// texel; the cube-map faces (bilinear) and the planar views, six and two
// layers a reflector (src/optics.rs ViewImages: premultiplied, alpha the
// coverage).
layout(set = 0, binding = 5) uniform sampler2DArray environment_map;
layout(set = 0, binding = 6) uniform sampler2DArray cube_faces;
layout(set = 0, binding = 7) uniform sampler2DArray planar_views;

// What a ray along eye-space unit `d` sees when it meets nothing: the
// environment image's texel in that world direction (nearest), or the
// environment colour.
vec3 environment_seen(vec3 d) {
    uvec4 image = world.environment_image;
    if (image.z == 0u) {
        return world.environment.rgb;
    }
    vec3 w = normalize(mat3(shadows.eye_to_world) * d);
    float u = 0.5 + atan(w.x, -w.z) / 6.28318530718;
    float v = acos(clamp(w.y, -1.0, 1.0)) / 3.14159265359;
    uint x = min(uint(max(floor(u * float(image.x)), 0.0)), image.x - 1u);
    uint y = min(uint(max(floor(v * float(image.y)), 0.0)), image.y - 1u);
    return texelFetch(environment_map, ivec3(x, y, 0), 0).rgb;
}

// The nearest hit at t > t_min of the ray o + t d (object space) with a
// shape, both sides: its t (or -1) and object-space normal.
float shape_hit(bool plane, vec3 o, vec3 d, float t_min, out vec3 n) {
    n = vec3(0.0, 1.0, 0.0);
    if (plane) {
        if (d.y == 0.0) {
            return -1.0;
        }
        float t = -o.y / d.y;
        vec3 q = o + t * d;
        return (t > t_min && abs(q.x) <= 1.0 && abs(q.z) <= 1.0) ? t : -1.0;
    }
    float a = dot(d, d);
    float t0 = -dot(o, d) / a;
    vec3 closest = o + t0 * d;
    float h2 = 1.0 - dot(closest, closest);
    if (h2 < 0.0) {
        return -1.0;
    }
    float h = sqrt(h2 / a);
    float t = t0 - h > t_min ? t0 - h : t0 + h;
    n = o + t * d;
    return t > t_min ? t : -1.0;
}

// Object k's eye-space unit normal from its object-space normal: the
// inverse transpose of model-view is the transpose of eye_to_object.
vec3 traced_normal(int k, vec3 n_object) {
    return safe_normalize(transpose(mat3(world.traced[k].eye_to_object)) * n_object);
}

// The formula at eye-space P (unit normal N) on object k, seen from the
// unit direction V, with its shadows: light_sum with object k's material.
vec3 lit_seen(int k, vec3 P, vec3 N, vec3 V) {
    Traced o = world.traced[k];
    vec3 color = o.emission.rgb + frame.global_ambient.rgb * o.ambient.rgb;
    for (uint i = 0u; i < o.lights.y; ++i) {
        int index = int(o.lights.x + i);
        Light light = frame.lights[index];
        vec3 L;
        float att = 1.0;
        float spot = 1.0;
        if (light.position.w == 0.0) {
            L = light.position.xyz;
        } else {
            vec3 to_light = light.position.xyz - P;
            L = safe_normalize(to_light);
            float d = length(to_light);
            float denominator = light.attenuation.x + light.attenuation.y * d + light.attenuation.z * d * d;
            att = denominator > 1.0 ? 1.0 / denominator : 1.0;
            if (light.spot.w >= -1.0) {
                float c = dot(-L, light.spot.xyz);
                spot = c >= light.spot.w ? spec_pow(max(c, 0.0), light.attenuation.w) : 0.0;
            }
        }
        float n_dot_l = dot(N, L);
        vec3 term = light.ambient.rgb * o.ambient.rgb;
        if (n_dot_l > 0.0) {
            float s = o.specular.w > 0.5 ? dot(reflect(-L, N), V) : dot(N, safe_normalize(L + V));
            vec3 direct = n_dot_l * light.diffuse.rgb * o.diffuse.rgb
                + spec_pow(s, o.ambient.w) * light.specular.rgb * o.specular.rgb;
            if (SHADOWS && o.emission.w > 0.5 && light_casts_shadows(index)) {
                direct *= shadow_visibility(index, light.position, P, N, L, k);
            }
            term += direct;
        }
        color += (att * spot) * term;
    }
    return clamp(color, 0.0, 1.0);
}

// What the ray from eye-space `origin` along unit `dir` sees: the nearest
// object but `skip` drawn in `skip`'s viewport, lit there as seen along
// the ray, or the environment.
vec3 seen(vec3 origin, vec3 dir, int skip) {
    uint group = world.traced[skip].lights.z;
    float t_min = 1e-5 * (1.0 + length(origin));
    float best = 3.0e38;
    int hit = -1;
    vec3 hit_normal = vec3(0.0);
    int count = int(world.environment.w);
    for (int k = 0; k < count; ++k) {
        if (k == skip || world.traced[k].lights.z != group) {
            continue;
        }
        mat4 m = world.traced[k].eye_to_object;
        vec3 n;
        float t = shape_hit(world.traced[k].diffuse.w > 0.5, (m * vec4(origin, 1.0)).xyz, mat3(m) * dir, t_min, n);
        if (t > 0.0 && t < best) {
            best = t;
            hit = k;
            hit_normal = n;
        }
    }
    if (hit < 0) {
        return environment_seen(dir);
    }
    vec3 P = origin + best * dir;
    return lit_seen(hit, P, traced_normal(hit, hit_normal), -dir);
}

// What a ray from the centre of the cube map of layers base.. along
// eye-space unit `d` sees: the face its largest world component points at
// (src/optics.rs CUBE_FACES), read bilinearly, over the environment.
vec3 cube_seen(int base, vec3 d) {
    vec3 w = mat3(shadows.eye_to_world) * d;
    vec3 a = abs(w);
    int face;
    vec3 forward;
    vec3 up = vec3(0.0, 1.0, 0.0);
    if (a.x >= a.y && a.x >= a.z) {
        face = w.x >= 0.0 ? 0 : 1;
        forward = vec3(w.x >= 0.0 ? 1.0 : -1.0, 0.0, 0.0);
    } else if (a.y >= a.z) {
        face = w.y >= 0.0 ? 2 : 3;
        forward = vec3(0.0, w.y >= 0.0 ? 1.0 : -1.0, 0.0);
        up = vec3(0.0, 0.0, forward.y);
    } else {
        face = w.z >= 0.0 ? 4 : 5;
        forward = vec3(0.0, 0.0, w.z >= 0.0 ? 1.0 : -1.0);
    }
    vec3 right = cross(forward, up);
    // Right is +x, up is the top row: the face's view, 90 degrees square.
    vec2 uv = vec2(dot(w, right), -dot(w, up)) / max(dot(w, forward), 1e-20) * 0.5 + 0.5;
    // Level 0 explicitly: this runs in non-uniform control flow.
    vec4 c = textureLod(cube_faces, vec3(uv, float(base + face)), 0.0);
    return c.rgb + (1.0 - c.a) * environment_seen(d);
}

// What a planar reflector's view `layer` shows at this fragment's pixel
// (its mirror view flipped left to right), over the environment along `d`.
vec3 planar_seen(int layer, bool mirror, vec3 d) {
    ivec2 p = ivec2(gl_FragCoord.xy);
    if (mirror) {
        p.x = textureSize(planar_views, 0).x - 1 - p.x;
    }
    vec4 c = texelFetch(planar_views, ivec3(p, layer), 0);
    return c.rgb + (1.0 - c.a) * environment_seen(d);
}

// The refracted ray through object k (a sphere), entered at P (unit
// normal N, outward) along unit I: where it leaves (`origin`, unit `dir`),
// or false if it stays trapped (and is black).
bool exit_ray(int k, vec3 P, vec3 N, vec3 I, float ior, out vec3 origin, out vec3 dir) {
    origin = P;
    dir = I;
    if (dot(N, I) < 0.0) {
        dir = refract(I, N, 1.0 / ior);
        if (dot(dir, dir) == 0.0) {
            return false;
        }
        dir = normalize(dir);
    }
    mat4 m = world.traced[k].eye_to_object;
    for (int bounce = 0; bounce <= MAX_INTERNAL; ++bounce) {
        // The far root: where the ray leaves the sphere.
        vec3 o = (m * vec4(origin, 1.0)).xyz;
        vec3 d = mat3(m) * dir;
        float a = dot(d, d);
        float t0 = -dot(o, d) / a;
        vec3 closest = o + t0 * d;
        float t = t0 + sqrt(max(1.0 - dot(closest, closest), 0.0) / a);
        vec3 q = origin + t * dir;
        vec3 out_normal = traced_normal(k, o + t * d);
        vec3 out_dir = refract(dir, -out_normal, ior);
        origin = q;
        if (dot(out_dir, out_dir) > 0.0) {
            dir = normalize(out_dir);
            return true;
        }
        dir = normalize(reflect(dir, -out_normal));
    }
    return false;
}

// A fragment's colour with its material's reflect and refract shares:
// `lit` its lit colour at eye-space P (unit normal N), I the unit ray from
// the eye (or the view direction) to P.
vec3 with_optics(vec3 lit, vec3 P, vec3 N, vec3 I) {
    if (!OPTICS) {
        return lit;
    }
    int k = int(draw.lights.z);
    float r = draw.optics.x;
    float t = REFRACTS ? draw.optics.y : 0.0;
    // src/optics.rs codes: 0 ray-cast, 1 + n the n-th cube map, -(1 + n) the
    // n-th planar reflector.
    int method = int(draw.optics.w);
    bool planar = OPTICS_PATH == 0 ? method < 0 : OPTICS_PATH == 3;
    bool cube = OPTICS_PATH == 0 ? method > 0 : OPTICS_PATH == 2;
    vec3 c = (1.0 - r - t) * lit;
    vec3 r_dir = normalize(reflect(I, N));
    if (planar) {
        int layer = 2 * (-method - 1);
        c += r * planar_seen(layer, true, r_dir) + t * planar_seen(layer + 1, false, I);
        return clamp(c, 0.0, 1.0);
    }
    // The refracted ray as it leaves the object: through a sphere exactly,
    // a plane (a thin sheet) lets it through as it came, and any other mesh
    // (cube-mapped) bends it where it enters only.
    float shape = k < MAX_TRACED ? world.traced[k].diffuse.w : 2.0;
    vec3 t_origin = P;
    vec3 t_dir = I;
    if (t > 0.0 && shape < 0.5) {
        if (!exit_ray(k, P, N, I, draw.optics.z, t_origin, t_dir)) {
            t = 0.0;
        }
    } else if (t > 0.0 && shape > 1.5) {
        // Into the mesh through a front face, out of it through a back one.
        bool entering = dot(N, I) < 0.0;
        t_dir = entering ? refract(I, N, 1.0 / draw.optics.z) : refract(I, -N, draw.optics.z);
        if (dot(t_dir, t_dir) == 0.0) {
            t = 0.0;
        }
        t_dir = safe_normalize(t_dir);
    }
    if (cube) {
        int base = 6 * (method - 1);
        c += r * cube_seen(base, r_dir);
        if (t > 0.0) {
            c += t * cube_seen(base, t_dir);
        }
        return clamp(c, 0.0, 1.0);
    }
    // The mirror ray, then the refracted one, through one `seen`: its code
    // (every shadow test of what the rays meet) is in the shader once.
    for (int j = 0; j < 2; ++j) {
        float share = j == 0 ? r : t;
        if (share > 0.0) {
            c += share * seen(j == 0 ? P : t_origin, j == 0 ? r_dir : t_dir, k);
        }
    }
    return clamp(c, 0.0, 1.0);
}
#endif
