#version 450
// Object space -> eye space (lighting) and clip space (rasterisation).
// Matrices are computed on the CPU in f64, the normal matrix as the inverse
// transpose of the model-view matrix (lecture: "Normal Transformation").

#define VERTEX_STAGE
#include "lighting.glsl"
#include "interface.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

struct Object {
    mat4 mvp;
    mat4 model_view;
    mat4 normal_matrix; // upper 3x3 used
};

layout(std430, set = 0, binding = 1) readonly buffer Objects {
    Object objects[];
};

void main() {
    // The index comes from push constants, so it is the same for the whole
    // draw and a software rasteriser loads the matrices once, not per vertex.
    Object object = objects[draw.lights.z];
    vec4 p = vec4(in_position, 1.0);
    gl_Position = object.mvp * p;
    vec3 P = (object.model_view * p).xyz;
    vec3 N = safe_normalize(mat3(object.normal_matrix) * in_normal);
#if defined(SHADING_PHONG)
    v_position = P;
    v_normal = N;
#else
    v_colour = light_model(P, N);
#endif
}
