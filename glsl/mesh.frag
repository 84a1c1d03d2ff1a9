#version 450
#include "lighting.glsl"
#include "interface.glsl"
#include "output.glsl"

layout(location = 0) out vec4 out_color;

#if defined(RAY_CAST)
#include "objects.glsl"

// The ray-cast sphere is never nearer than its bounding polyhedron.
layout(depth_greater) out float gl_FragDepth;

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
    float t = t0 - sqrt(h2 / a);
    // The same t along the ray in eye space, in normal space and in clip space.
    vec3 P = ORTHOGRAPHIC ? v_position - vec3(0.0, 0.0, t) : t * v_position;
    vec3 N = safe_normalize(v_normal_origin + t * v_normal_direction);
    vec2 zw = v_clip_zw.xy + t * v_clip_zw.zw;
    gl_FragDepth = zw.x / zw.y;
    out_color = vec4(finish(light_model(P, N)), 1.0);
}
#else
void main() {
#if defined(SHADING_PHONG)
    // Interpolated normals are renormalised before lighting (Phong shading).
    out_color = vec4(finish(light_model(v_position, safe_normalize(v_normal))), 1.0);
#else
    out_color = vec4(finish(v_color), 1.0);
#endif
}
#endif
