#version 450
#include "lighting.glsl"
#include "interface.glsl"
#include "output.glsl"

layout(location = 0) out vec4 out_colour;

void main() {
#if defined(SHADING_PHONG)
    // Interpolated normals are renormalised before lighting (Phong shading).
    out_colour = vec4(finish(light_model(v_position, safe_normalize(v_normal))), 1.0);
#else
    out_colour = vec4(finish(v_colour), 1.0);
#endif
}
