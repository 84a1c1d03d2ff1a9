#version 450
#extension GL_EXT_control_flow_attributes : require // [[unroll]] in shadows.glsl
#include "interface.glsl"
#include "lighting.glsl"
#include "output.glsl"

layout(location = 0) out vec4 out_color;

#include "objects.glsl"
#include "optics.glsl"

#if defined(MAPPED) && !defined(RAY_CAST)
// The draw's texture maps (set 1; a white texel for a map it has not).
layout(set = 1, binding = 0) uniform sampler2D diffuse_map;
layout(set = 1, binding = 1) uniform sampler2D specular_map;
layout(set = 1, binding = 2) uniform sampler2D emission_map;
#endif

// The maps' texels at the fragment (white without a map): sampled with
// implicit derivatives, so in uniform control flow, at the top of main.
struct Texels {
    vec3 diffuse;
    vec3 specular;
    vec3 emission;
};

Texels texels() {
    Texels t = Texels(vec3(1.0), vec3(1.0), vec3(1.0));
#if defined(MAPPED) && !defined(RAY_CAST)
#if defined(INTERP_SCREEN) && !defined(SHADING_FLAT)
    vec2 uv = v_uv / v_w;
#else
    vec2 uv = v_uv;
#endif
    if (TEXTURED) {
        t.diffuse = texture(diffuse_map, uv).rgb;
    }
    if (SPECULAR_MAPPED) {
        t.specular = texture(specular_map, uv).rgb;
    }
    if (EMISSION_MAPPED) {
        t.emission = texture(emission_map, uv).rgb;
    }
#endif
    return t;
}

// A draw with maps: its ambient and diffuse terms (`primary`), specular
// terms (`secondary`) and emission, each times its map's texel.
vec3 mapped(vec3 primary, vec3 secondary, Texels t) {
    vec3 c = primary * t.diffuse + secondary * t.specular + draw.emission.rgb * t.emission;
    return clamp(c, 0.0, 1.0);
}

// The unit ray from the eye to eye-space point P.
vec3 view_ray(vec3 P) {
    return ORTHOGRAPHIC ? vec3(0.0, 0.0, -1.0) : normalize(P);
}

#if defined(RAY_CAST)

#if !defined(RAY_CAST_BACK)
// The ray-cast sphere is never nearer than its bounding polyhedron's front.
layout(depth_greater) out float gl_FragDepth;
#endif

// A built-in sphere drawn as its bounding polyhedron: the pixel's ray meets
// the exact unit sphere of the object's space, which is lit there with its
// exact normal. src/reference/analytic.rs does the same in f64.
void main() {
    vec3 o = v_ray_origin;
    vec3 d = v_ray_direction;
    // |o + t d| = 1, solved about the ray's closest point to the centre
    // (t0), which keeps the root accurate however far away the eye is.
    float a = dot(d, d);
    float t0 = -dot(o, d) / a;
    vec3 closest = o + t0 * d;
    float h2 = 1.0 - dot(closest, closest);
    if (h2 < 0.0) {
        discard;
    }
    float half_chord = sqrt(h2 / a);
    float t = t0 - half_chord;
    // The same t along the ray in clip space, in eye space and in normal space.
    vec2 zw = v_clip_zw.xy + t * v_clip_zw.zw;
    if (zw.y <= 0.0 || zw.x < 0.0) {
        // The near side is clipped away (the near plane cuts the sphere, or
        // the eye is inside it): the ray meets the far side, which faces
        // away from the viewer, as the analytic reference has it.
        if (CULL_BACK) {
            discard;
        }
        t = t0 + half_chord;
        zw = v_clip_zw.xy + t * v_clip_zw.zw;
        if (zw.y <= 0.0 || zw.x < 0.0) {
            discard;
        }
    }
    if (zw.x > zw.y) {
        discard; // beyond the far plane
    }
    vec3 P = ORTHOGRAPHIC ? v_position - vec3(0.0, 0.0, t) : t * v_position;
    vec3 N = safe_normalize(v_normal_origin + t * v_normal_direction);
    gl_FragDepth = zw.x / zw.y;
    out_color = vec4(finish(with_optics(light_model(P, N), P, N, view_ray(P))), 1.0);
}
#else
void main() {
    Texels t = texels();
#if defined(SHADING_PHONG)
    // Interpolated normals are renormalised before lighting (Phong shading).
    vec3 P = SCREEN_LINEAR(v_position);
    vec3 N = safe_normalize(SCREEN_LINEAR(v_normal));
    vec3 lit;
    if (APART) {
        mat4x3 unused;
        vec3 rest;
        mat4x3 rest_unused;
        vec3 c = light_sum_apart(P, N, false, unused, rest, rest_unused);
        vec3 k = VERTEX_COLORS ? SCREEN_LINEAR(v_vertex_color) : vec3(1.0);
        lit = mapped(c * k, rest, t);
    } else {
        lit = light_model(P, N);
    }
    out_color = vec4(finish(with_optics(lit, P, N, view_ray(P))), 1.0);
#elif defined(SHADOWED)
    // Lit per vertex (flat or Gouraud), shadowed here.
    vec3 c = SCREEN_LINEAR(v_color);
    vec3 rest = ANY_MAP ? SCREEN_LINEAR(v_rest) : vec3(0.0);
    if (draw.lights.w != 0u) {
        mat4x3 parts = mat4x3(SCREEN_LINEAR(v_shadowed0), SCREEN_LINEAR(v_shadowed1),
                              SCREEN_LINEAR(v_shadowed2), SCREEN_LINEAR(v_shadowed3));
        mat4x3 rest_parts = ANY_MAP
            ? mat4x3(SCREEN_LINEAR(v_rest_shadowed0), SCREEN_LINEAR(v_rest_shadowed1),
                     SCREEN_LINEAR(v_rest_shadowed2), SCREEN_LINEAR(v_rest_shadowed3))
            : mat4x3(0.0);
        vec3 rest_seen;
        c += shadowed_terms_apart(v_eye, safe_normalize(v_eye_normal), parts, rest_parts, rest_seen);
        rest += rest_seen;
    }
    c = ANY_MAP ? mapped(c, rest, t) : clamp(c, 0.0, 1.0);
    // Lit per vertex; reflected and refracted rays traced per fragment.
    vec3 N = safe_normalize(v_eye_normal);
    out_color = vec4(finish(with_optics(c, v_eye, N, view_ray(v_eye))), 1.0);
#elif defined(SHADING_GOURAUD)
    vec3 c = SCREEN_LINEAR(v_color);
    if (ANY_MAP) {
        c = mapped(c, SCREEN_LINEAR(v_rest), t);
    }
    out_color = vec4(finish(c), 1.0);
#else
    vec3 c = ANY_MAP ? mapped(v_color, v_rest, t) : v_color;
    out_color = vec4(finish(c), 1.0);
#endif
}
#endif
