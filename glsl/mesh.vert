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
#if defined(SHADING_PHONG)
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
    v_color = light_sum(P, N, true, parts) * w;
    v_shadowed0 = parts[0] * w;
    v_shadowed1 = parts[1] * w;
    v_shadowed2 = parts[2] * w;
    v_shadowed3 = parts[3] * w;
    v_eye = P;
    v_eye_normal = N;
#elif defined(SHADING_GOURAUD)
    v_color = light_model(P, N) * w;
#else
    v_color = light_model(P, N); // flat: not interpolated
#endif
}
