// The varyings between mesh.vert and mesh.frag, chosen by the variant macros
// build.rs defines: SHADING_FLAT | SHADING_GOURAUD | SHADING_PHONG, and
// INTERP_SCREEN for the lecture's scan-line (screen-linear) interpolation.

#ifdef VERTEX_STAGE
#define IO out
#else
#define IO in
#endif

#define INTERP smooth
#if defined(INTERP_SCREEN) && !defined(SHADING_FLAT)
// Screen-linear interpolation, carried by perspective-correct interpolation:
// each attribute is written times its vertex's clip w, and w alongside; the
// perspective-correct ratio of the two is the attribute interpolated linearly
// in screen space. (`noperspective` says it directly, but Mesa's clipper
// divides by zero with it when a triangle is clipped against two planes.)
// Flat shading interpolates nothing.
layout(location = 7) smooth IO float v_w;
#define SCREEN_LINEAR(v) ((v) / v_w)
#else
#define SCREEN_LINEAR(v) (v)
#endif

#if defined(SHADING_FLAT)
// Vulkan's provoking vertex is the first of each triangle; the flat mesh gives
// every corner the face normal, so the face gets one colour.
layout(location = 0) flat IO vec3 v_color;
#elif defined(SHADING_GOURAUD)
layout(location = 0) INTERP IO vec3 v_color;
#elif defined(SHADING_PHONG)
// The draw's material, read from the push constants by the vertex stage and
// passed on flat (lighting.glsl, draw_material): lavapipe reads a flat input
// once a triangle, where it loads push constants again for every fragment.
// Locations 8-11: no Phong variant is SHADOWED, whose inputs they are
// otherwise, and Vulkan guarantees locations 0-15 only.
layout(location = 8) flat IO vec3 v_base; // emission + global ambient * ambient
layout(location = 9) flat IO vec3 v_ambient;
layout(location = 10) flat IO vec3 v_diffuse;
layout(location = 11) flat IO vec4 v_specular; // w: the specular exponent
#if defined(SHADOWED)
#error "SHADOWED's inputs share locations 8-11 with the Phong material"
#endif
#if !defined(VERTEX_STAGE)
#define MATERIAL_FROM_VERTEX
#endif
layout(location = 0) INTERP IO vec3 v_position;
#if !defined(RAY_CAST)
layout(location = 1) INTERP IO vec3 v_normal;
#else
// The pixel's ray r(t) in object space (origin, direction), and what the
// normal (normal matrix * r) and clip z, w (mvp * r) are along it. Each is an
// affine function of the eye-space point, so perspective-correct
// interpolation gives it exactly, and the fragment shader needs no matrices.
layout(location = 2) INTERP IO vec3 v_ray_origin;
layout(location = 3) INTERP IO vec3 v_ray_direction;
layout(location = 4) INTERP IO vec3 v_normal_origin;
layout(location = 5) INTERP IO vec3 v_normal_direction;
layout(location = 6) INTERP IO vec4 v_clip_zw; // origin's z, w, then direction's
#endif
#else
#error "one of SHADING_FLAT, SHADING_GOURAUD, SHADING_PHONG must be defined"
#endif

#if defined(SHADOWED)
// Lit per vertex, shadowed per fragment: v_color holds everything but the
// direct (diffuse and specular) terms of the first SHADOW_SLOTS shadow-
// casting lights, which come separately, to be scaled by each light's
// visibility at the fragment; the fragment's eye-space point and normal
// (perspective-correct) are where it is looked up.
#define SHADOW_SLOTS 4
#if defined(SHADING_FLAT)
#define SHADOWED_IO flat
#else
#define SHADOWED_IO INTERP
#endif
layout(location = 8) SHADOWED_IO IO vec3 v_shadowed0;
layout(location = 9) SHADOWED_IO IO vec3 v_shadowed1;
layout(location = 10) SHADOWED_IO IO vec3 v_shadowed2;
layout(location = 11) SHADOWED_IO IO vec3 v_shadowed3;
#if defined(SHADING_FLAT)
layout(location = 13) flat IO vec3 v_eye_normal;
#else
layout(location = 13) smooth IO vec3 v_eye_normal;
#endif
layout(location = 12) smooth IO vec3 v_eye;
#endif

// Texture maps and vertex colours (TEXTURED, VERTEX_COLORS in
// lighting.glsl), in the MAPPED variants: the texture coordinate,
// perspective-correct (screen-linear with INTERP_SCREEN, as every
// attribute then is); a Phong fragment's vertex colour, interpolated like
// its normal; and a per-vertex draw's terms a texel does not modulate
// (emission and specular), apart from v_color's (and, where shadows fall,
// from the shadowed lights'). Locations 1-5 are the Phong and ray-cast
// variants' only otherwise. The other variants have plain variables of
// the same names, which nothing reads: the compiler drops them.
#if defined(MAPPED) && !defined(RAY_CAST)
#define MAPPED_IO(loc, interpolation) layout(location = loc) interpolation IO
#else
#define MAPPED_IO(loc, interpolation)
#endif
MAPPED_IO(14, smooth) vec2 v_uv;
#if defined(SHADING_PHONG)
MAPPED_IO(15, INTERP) vec3 v_vertex_color;
#elif defined(SHADING_FLAT)
MAPPED_IO(1, flat) vec3 v_rest;
#else
MAPPED_IO(1, INTERP) vec3 v_rest;
#endif
#if defined(SHADOWED)
MAPPED_IO(2, SHADOWED_IO) vec3 v_rest_shadowed0;
MAPPED_IO(3, SHADOWED_IO) vec3 v_rest_shadowed1;
MAPPED_IO(4, SHADOWED_IO) vec3 v_rest_shadowed2;
MAPPED_IO(5, SHADOWED_IO) vec3 v_rest_shadowed3;
#endif
