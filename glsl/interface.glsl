// The varyings between mesh.vert and mesh.frag, chosen by the variant macros
// build.rs defines: SHADING_FLAT | SHADING_GOURAUD | SHADING_PHONG, and
// INTERP_SCREEN for the lecture's scan-line (screen-linear) interpolation.

#ifdef INTERP_SCREEN
#define INTERP noperspective
#else
#define INTERP smooth
#endif

#ifdef VERTEX_STAGE
#define IO out
#else
#define IO in
#endif

#if defined(SHADING_FLAT)
// Vulkan's provoking vertex is the first of each triangle; the flat mesh gives
// every corner the face normal, so the face gets one colour.
layout(location = 0) flat IO vec3 v_colour;
#elif defined(SHADING_GOURAUD)
layout(location = 0) INTERP IO vec3 v_colour;
#elif defined(SHADING_PHONG)
layout(location = 0) INTERP IO vec3 v_position;
layout(location = 1) INTERP IO vec3 v_normal;
#else
#error "one of SHADING_FLAT, SHADING_GOURAUD, SHADING_PHONG must be defined"
#endif
