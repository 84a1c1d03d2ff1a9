#version 450
#extension GL_EXT_control_flow_attributes : require // [[unroll]] in shadows.glsl
// Object space -> eye space (lighting) and clip space (rasterisation).
// Matrices are computed on the CPU in f64, the normal matrix as the inverse
// transpose of the model-view matrix (lecture: "Normal Transformation").

#define VERTEX_STAGE
#include "interface.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
#if defined(MAPPED)
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_color; // RGB, 8-bit UNORM
#else
const vec2 in_uv = vec2(0.0);
const vec4 in_color = vec4(1.0);
#endif

#include "objects.glsl"

void main() {
    // The index comes from push constants, so it is the same for the whole
    // draw and a software rasteriser loads the matrices once, not per vertex.
    Object object = objects[draw.lights.z];
    vec4 p = vec4(in_position, 1.0);
    gl_Position = object.mvp * p;
    vec3 P = (object.model_view * p).xyz;
    vec3 N = safe_normalize(mat3(object.normal_matrix) * in_normal);
#if defined(INTERP_SCREEN) && !defined(SHADING_FLAT)
    float w = gl_Position.w; // see SCREEN_LINEAR in interface.glsl
    v_w = w;
#else
    float w = 1.0;
#endif
#if defined(INTERP_SCREEN) && !defined(SHADING_FLAT)
    v_uv = ANY_MAP ? in_uv * w : vec2(0.0);
#else
    v_uv = ANY_MAP ? in_uv : vec2(0.0);
#endif
#if defined(SHADING_PHONG)
    v_vertex_color = VERTEX_COLORS ? in_color.rgb * w : vec3(0.0);
    Material m = draw_material();
    v_base = m.base;
    v_ambient = m.ambient;
    v_diffuse = m.diffuse;
    v_specular = vec4(m.specular, m.exponent);
    v_position = P * w;
#if !defined(RAY_CAST)
    v_normal = N * w;
#else
    // The ray through P: from the eye (perspective), or along -Z (orthographic).
    vec3 origin = ORTHOGRAPHIC ? P : vec3(0.0);
    vec3 direction = ORTHOGRAPHIC ? vec3(0.0, 0.0, -1.0) : P;
    vec3 o = (object.inverse_model_view * vec4(origin, 1.0)).xyz;
    vec3 d = mat3(object.inverse_model_view) * direction;
    v_ray_origin = o;
    v_ray_direction = d;
    v_normal_origin = mat3(object.normal_matrix) * o;
    v_normal_direction = mat3(object.normal_matrix) * d;
    v_clip_zw = vec4((object.mvp * vec4(o, 1.0)).zw, (object.mvp * vec4(d, 0.0)).zw);
#endif
#elif defined(SHADOWED)
    // Unclamped: the fragment adds the shadowed lights' terms, then clamps.
    // Split is a constant here: a light counts as shadowed only where shadows
    // fall on the draw, so `draw.lights.w != 0u` would mean the same, but the
    // compiler could not see that the per-vertex shadow lookup is then never
    // taken, and kept it: 55 of this stage's 76 KB of SPIR-V.
    mat4x3 parts;
    vec3 rest;
    mat4x3 rest_parts;
    vec3 c = light_sum_apart(P, N, true, parts, rest, rest_parts);
    if (APART) {
        // The vertex colour multiplies what it replaces, here; the
        // texels, per fragment.
        vec3 k = VERTEX_COLORS ? in_color.rgb : vec3(1.0);
        c *= k;
        parts = mat4x3(parts[0] * k, parts[1] * k, parts[2] * k, parts[3] * k);
        if (!ANY_MAP) {
            c += rest + draw.emission.rgb;
            parts += rest_parts;
        }
    }
    v_color = c * w;
    v_shadowed0 = parts[0] * w;
    v_shadowed1 = parts[1] * w;
    v_shadowed2 = parts[2] * w;
    v_shadowed3 = parts[3] * w;
    v_rest = ANY_MAP ? rest * w : vec3(0.0);
    v_rest_shadowed0 = ANY_MAP ? rest_parts[0] * w : vec3(0.0);
    v_rest_shadowed1 = ANY_MAP ? rest_parts[1] * w : vec3(0.0);
    v_rest_shadowed2 = ANY_MAP ? rest_parts[2] * w : vec3(0.0);
    v_rest_shadowed3 = ANY_MAP ? rest_parts[3] * w : vec3(0.0);
    v_eye = P;
    v_eye_normal = N;
#else
    // Flat and Gouraud: with maps, the ambient and diffuse sum and the
    // specular one each clamped, as OpenGL clamps its primary and secondary
    // colours; the fragment modulates and adds them, and the emission.
    vec3 c;
    if (APART) {
        mat4x3 unused;
        vec3 rest;
        mat4x3 rest_unused;
        c = light_sum_apart(P, N, false, unused, rest, rest_unused);
        c *= VERTEX_COLORS ? in_color.rgb : vec3(1.0);
        if (ANY_MAP) {
            c = clamp(c, 0.0, 1.0);
            rest = clamp(rest, 0.0, 1.0);
        } else {
            c = clamp(c + rest + draw.emission.rgb, 0.0, 1.0);
        }
        v_rest = ANY_MAP ? rest * w : vec3(0.0);
    } else {
        c = light_model(P, N);
        v_rest = vec3(0.0);
    }
    v_color = c * w; // flat: w is 1, and nothing is interpolated
#endif
}
