#version 450
#extension GL_EXT_control_flow_attributes : require // [[unroll]] in shadows.glsl
// The cost floor of a scene's triangles (`shadelab bench --floor`): the same
// vertex fetch and transform as mesh.vert, nothing lit, nothing passed on.

#include "lighting.glsl"

layout(location = 0) in vec3 in_position;

#include "objects.glsl"

void main() {
    gl_Position = objects[draw.lights.z].mvp * vec4(in_position, 1.0);
}
