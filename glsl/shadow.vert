#version 450
#extension GL_EXT_control_flow_attributes : require // [[unroll]] in shadows.glsl
// The shadow pass: a caster's vertices into one shadow-map layer, depth only
// (the layer is draw.lights.w, the object draw.lights.z).

// The shadow maps are advanced shading: their uniforms are compiled in.
#define ADVANCED
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;

#include "objects.glsl"

void main() {
    vec4 eye = objects[draw.lights.z].model_view * vec4(in_position, 1.0);
    gl_Position = shadows.layers[draw.lights.w].eye_to_clip * eye;
}
