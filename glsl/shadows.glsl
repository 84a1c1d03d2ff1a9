// Shadow maps (src/renderer/shadow plan, src/vk/upload.rs): one depth layer
// per directional or spot light, six (a cube's faces, +X -X +Y -Y +Z -Z) per
// point light, all of one size in one array. A surface point is looked up
// in its light's layer, displaced along its normal by about a texel's
// footprint (more at grazing light) and compared with a depth bias derived
// from the texel's footprint and the slope; PCF averages 3 x 3 bilinear
// comparisons (the fraction of a 4 x 4 texel neighbourhood that is lit).
//
// Built-in spheres, planes and cubes cast by ray instead (src/shadows.rs
// RayTest): the segment from the point to the light meets their exact
// shapes or not, as in the analytic reference.
//
// Its loops' [[unroll]] needs GL_EXT_control_flow_attributes, which every
// stage that includes this file requires after its #version (a directive
// for the whole shader goes before any other token).

#if !defined(ADVANCED)
// Without the lecture's advanced shading (build.rs's plain variants): no
// shadows, and none of their code for the driver to compile.
const bool SHADOWS = false;
bool light_casts_shadows(int index) {
    return false;
}
float shadow_visibility(int index, vec4 light_position, vec3 P, vec3 N, vec3 L, int self_object) {
    return 1.0;
}
#else
// Some light of the frame casts shadows (the buffers are bound either way).
layout(constant_id = 38) const bool SHADOWS = false;
layout(constant_id = 39) const bool SHADOW_PCF = true;
// Some light has shadow maps; the shapes ray-cast casters have (a bit each:
// 1 sphere, 2 plane, 4 cube). What a frame lacks is compiled out: lavapipe
// runs every branch a fragment's lanes might take.
layout(constant_id = 40) const bool SHADOW_MAPS = true;
layout(constant_id = 41) const int SHADOW_SHAPES = 7;

struct ShadowLayer {
    mat4 eye_to_clip; // eye space -> the layer's clip space
    vec4 info;        // x: texel footprint (world units; per unit of w if perspective),
                      // y: 1 if perspective, z, w: the layer's near and far distances
};

struct ShadowCaster {
    mat4 eye_to_object;
    vec4 cull; // point or spot light: the unit axis (eye space) of the cone from
               // the light that holds the caster, the cosine of its half angle;
               // directional: the centre (eye space) and radius of a sphere
               // that holds the caster
    vec4 info; // x: shape (0 sphere, 1 plane, 2 cube), y: object, z: the nearest
               // distance of that sphere from a point or spot light
};

#define MAX_SHADOW_LAYERS (6 * MAX_LIGHTS)
#define MAX_RAY_TESTS 80

// 15,680 bytes: within the 16 KiB of uniforms every device offers.
layout(std140, set = 0, binding = 2) uniform Shadows {
    mat4 eye_to_world;              // the camera's rotation back to world axes
    ivec4 light_layers[MAX_LIGHTS]; // x: first layer, y: layers, z: first caster, w: casters
    ShadowLayer layers[MAX_SHADOW_LAYERS];
    ShadowCaster casters[MAX_RAY_TESTS];
} shadows;

layout(set = 0, binding = 3) uniform sampler2DArrayShadow shadow_maps;

// Round spheres' ray tests compiled into the pipeline (src/shadows.rs
// SpecRay): eye-space centre, radius, and object * 32 + 16 (if the light
// is inside the sphere) + light, as
// specialization constants 100 + 5k .. 104 + 5k, so that no test reads a
// uniform; SPEC_RAYS of the 32 are live, the rest compile out.
layout(constant_id = 43) const int SPEC_RAYS = 0;
#define SPEC_RAY_CONSTANTS(k) layout(constant_id = 100 + 5 * k) const float SR_X##k = 0.0; layout(constant_id = 101 + 5 * k) const float SR_Y##k = 0.0; layout(constant_id = 102 + 5 * k) const float SR_Z##k = 0.0; layout(constant_id = 103 + 5 * k) const float SR_R##k = 0.0; layout(constant_id = 104 + 5 * k) const int SR_ID##k = 0;
SPEC_RAY_CONSTANTS(0)
SPEC_RAY_CONSTANTS(1)
SPEC_RAY_CONSTANTS(2)
SPEC_RAY_CONSTANTS(3)
SPEC_RAY_CONSTANTS(4)
SPEC_RAY_CONSTANTS(5)
SPEC_RAY_CONSTANTS(6)
SPEC_RAY_CONSTANTS(7)
SPEC_RAY_CONSTANTS(8)
SPEC_RAY_CONSTANTS(9)
SPEC_RAY_CONSTANTS(10)
SPEC_RAY_CONSTANTS(11)
SPEC_RAY_CONSTANTS(12)
SPEC_RAY_CONSTANTS(13)
SPEC_RAY_CONSTANTS(14)
SPEC_RAY_CONSTANTS(15)
SPEC_RAY_CONSTANTS(16)
SPEC_RAY_CONSTANTS(17)
SPEC_RAY_CONSTANTS(18)
SPEC_RAY_CONSTANTS(19)
SPEC_RAY_CONSTANTS(20)
SPEC_RAY_CONSTANTS(21)
SPEC_RAY_CONSTANTS(22)
SPEC_RAY_CONSTANTS(23)
SPEC_RAY_CONSTANTS(24)
SPEC_RAY_CONSTANTS(25)
SPEC_RAY_CONSTANTS(26)
SPEC_RAY_CONSTANTS(27)
SPEC_RAY_CONSTANTS(28)
SPEC_RAY_CONSTANTS(29)
SPEC_RAY_CONSTANTS(30)
SPEC_RAY_CONSTANTS(31)
#undef SPEC_RAY_CONSTANTS
// The same constants as arrays, for loops over the tests. A loop's count,
// SPEC_RAYS, is a constant, so the driver unrolls it and each test's values
// fold into its code, as if written out. Written out here, the 32 tests
// made Phong's fragment shader with shadows 75 KB of SPIR-V instead of 29,
// and the validation layer re-optimises and re-validates a shader's whole
// SPIR-V at every pipeline made from it.
#define MAX_SPEC_RAYS 32 // src/shadows.rs MAX_SPEC_RAYS
#define SR_BALL(k) vec4(SR_X##k, SR_Y##k, SR_Z##k, SR_R##k)
#define SR_BALLS vec4[](\
    SR_BALL(0), SR_BALL(1), SR_BALL(2), SR_BALL(3),\
    SR_BALL(4), SR_BALL(5), SR_BALL(6), SR_BALL(7),\
    SR_BALL(8), SR_BALL(9), SR_BALL(10), SR_BALL(11),\
    SR_BALL(12), SR_BALL(13), SR_BALL(14), SR_BALL(15),\
    SR_BALL(16), SR_BALL(17), SR_BALL(18), SR_BALL(19),\
    SR_BALL(20), SR_BALL(21), SR_BALL(22), SR_BALL(23),\
    SR_BALL(24), SR_BALL(25), SR_BALL(26), SR_BALL(27),\
    SR_BALL(28), SR_BALL(29), SR_BALL(30), SR_BALL(31))
#define SR_IDS int[](\
    SR_ID0, SR_ID1, SR_ID2, SR_ID3, SR_ID4, SR_ID5, SR_ID6, SR_ID7,\
    SR_ID8, SR_ID9, SR_ID10, SR_ID11, SR_ID12, SR_ID13, SR_ID14, SR_ID15,\
    SR_ID16, SR_ID17, SR_ID18, SR_ID19, SR_ID20, SR_ID21, SR_ID22, SR_ID23,\
    SR_ID24, SR_ID25, SR_ID26, SR_ID27, SR_ID28, SR_ID29, SR_ID30, SR_ID31)

// Whether the segment P + t D, 0 <= t <= t_max (inv_a = 1 / D.D), meets
// the ball of centre c and radius r: the same as meeting its surface
// when the light is outside the ball (src/shadows.rs compiles the exact
// test below for a light inside), at about half the cost.
bool ball_blocks(vec3 c, float r, vec3 P, vec3 D, float inv_a, float t_max) {
    vec3 v = c - P;
    float t = clamp(dot(v, D) * inv_a, 0.0, t_max);
    vec3 d = v - t * D;
    return dot(d, d) < r * r;
}

// Whether the segment P + t D, t_min < t < t_max (inv_a = 1 / D.D), meets
// the sphere of centre c and radius r at its surface.
bool sphere_blocks(vec3 c, float r, vec3 P, vec3 D, float inv_a, float t_min, float t_max) {
    vec3 v = c - P;
    float t0 = dot(v, D) * inv_a;
    vec3 q = v - t0 * D;
    float h2 = (r * r - dot(q, q)) * inv_a;
    float h = sqrt(max(h2, 0.0));
    // Without short-circuits, which would branch: lavapipe runs every
    // branch anyway, and pays for the masks.
    bvec2 near_root = bvec2(t0 - h > t_min, t0 - h < t_max);
    bvec2 far_root = bvec2(t0 + h > t_min, t0 + h < t_max);
    return all(bvec2(h2 >= 0.0, any(bvec2(all(near_root), all(far_root)))));
}

// Whether light `index` casts shadows (by map or by ray).
bool light_casts_shadows(int index) {
    ivec4 ll = shadows.light_layers[index];
    bool spec = false;
    int ids[MAX_SPEC_RAYS] = SR_IDS;
    [[unroll]] for (int k = 0; k < SPEC_RAYS; ++k) {
        spec = spec || (ids[k] & 15) == index;
    }
    return spec || ll.y > 0 || ll.w > 0;
}

// Whether the exact shape (0 sphere, 1 plane, 2 cube; object space) is met
// by the ray o + t d at some t_min < t < t_max, at its surface.
bool shape_meets(int shape, vec3 o, vec3 d, float t_min, float t_max) {
    if ((SHADOW_SHAPES & 1) != 0 && shape == 0) {
        // About the ray's closest point to the centre, as the ray-cast sphere.
        float a = dot(d, d);
        float t0 = -dot(o, d) / a;
        vec3 closest = o + t0 * d;
        float h2 = 1.0 - dot(closest, closest);
        if (h2 < 0.0) {
            return false;
        }
        float h = sqrt(h2 / a);
        return (t0 - h > t_min && t0 - h < t_max) || (t0 + h > t_min && t0 + h < t_max);
    }
    if ((SHADOW_SHAPES & 2) != 0 && shape == 1) {
        if (d.y == 0.0) {
            return false;
        }
        float t = -o.y / d.y;
        vec3 q = o + t * d;
        return t > t_min && t < t_max && abs(q.x) <= 1.0 && abs(q.z) <= 1.0;
    }
    if ((SHADOW_SHAPES & 4) == 0) {
        return false;
    }
    // The cube's slabs; a zero component is made tiny, keeping its sign.
    vec3 safe = mix(d, sign(d + 1e-37) * 1e-30, lessThan(abs(d), vec3(1e-30)));
    vec3 ta = (-1.0 - o) / safe;
    vec3 tb = (1.0 - o) / safe;
    vec3 tn = min(ta, tb);
    vec3 tf = max(ta, tb);
    float enter = max(max(tn.x, tn.y), tn.z);
    float leave = min(min(tf.x, tf.y), tf.z);
    return enter <= leave
        && ((enter > t_min && enter < t_max) || (leave > t_min && leave < t_max));
}

// Whether ray test i (of light `index`, eye-space position or, w = 0,
// direction; D from P towards it, as far as it is) meets the segment from
// eye-space point P to the light. The object being lit is skipped: every
// ray-cast shape is convex, so it cannot shadow its own lit side (and a
// tessellated sphere's points lie just inside the exact sphere).
bool ray_test_blocks(int i, bool directional, vec3 P, vec3 D, float len, float t_min, int self_object) {
    vec4 cull = shadows.casters[i].cull;
    vec4 info = shadows.casters[i].info;
    if (int(info.y) == self_object) {
        return false;
    }
    if (directional) {
        // The caster's bound must reach the ray P + t D, t > 0.
        vec3 v = cull.xyz - P;
        float along = dot(v, D);
        if (along < -cull.w || dot(v, v) - along * along > cull.w * cull.w) {
            return false;
        }
    } else if (len < info.z || dot(-D, cull.xyz) < cull.w * len) {
        // P is nearer the light than the caster, or outside its cone.
        return false;
    }
    mat4 m = shadows.casters[i].eye_to_object;
    vec3 o = (m * vec4(P, 1.0)).xyz;
    vec3 d = mat3(m) * D;
    return shape_meets(int(info.x), o, d, t_min, directional ? 3.0e38 : 1.0);
}

// Whether a ray-cast caster of light `index` meets the segment from P to
// the light. (lavapipe reads a uniform with a varying index a lane at a
// time, and runs every test's every branch: a test costs a 1024 x 1024
// frame about 11 ms there, so `auto` ray-casts only a few casters.)
bool ray_blocked(int index, vec4 light_position, vec3 P, int self_object) {
    ivec4 ll = shadows.light_layers[index];
    bool directional = light_position.w == 0.0;
    vec3 D = directional ? normalize(light_position.xyz) : light_position.xyz - P;
    float len = length(D);
    float t_min = 1e-5 * (1.0 + length(P)) / max(len, 1e-30);
    float t_max = directional ? 3.0e38 : 1.0;
    float inv_a = 1.0 / max(len * len, 1e-30);
    int blocked = 0;
    vec4 balls[MAX_SPEC_RAYS] = SR_BALLS;
    int ids[MAX_SPEC_RAYS] = SR_IDS;
    [[unroll]] for (int k = 0; k < SPEC_RAYS; ++k) {
        vec4 ball = balls[k];
        int id = ids[k];
        bool hit = (id & 16) != 0
            ? sphere_blocks(ball.xyz, ball.w, P, D, inv_a, t_min, t_max)
            : ball_blocks(ball.xyz, ball.w, P, D, inv_a, t_max);
        blocked |= int((id & 15) == index) & int((id >> 5) != self_object) & int(hit);
    }
    if (blocked != 0 || SHADOW_SHAPES == 0) {
        // (Without tests from the uniforms the loop is compiled out: lavapipe
        // would run its body once even for no iterations.)
        return blocked != 0;
    }
    for (int i = ll.z; i < ll.z + ll.w; ++i) {
        if (ray_test_blocks(i, directional, P, D, len, t_min, self_object)) {
            return true;
        }
    }
    return false;
}

// The fraction of light `index` (the frame's; eye-space position or, w = 0,
// direction) that reaches eye-space point P with unit normal N, L the unit
// vector towards the light there, on object `self_object`.
float shadow_visibility(int index, vec4 light_position, vec3 P, vec3 N, vec3 L, int self_object) {
    ivec4 ll = shadows.light_layers[index];
    if ((SPEC_RAYS > 0 || (SHADOW_SHAPES != 0 && ll.w > 0))
        && ray_blocked(index, light_position, P, self_object)) {
        return 0.0;
    }
    if (!SHADOW_MAPS || ll.y == 0) {
        return 1.0;
    }
    int layer = ll.x;
    if (ll.y == 6) {
        // The cube face the light sees P through: the major axis of the
        // world-space direction from the light.
        vec3 d = mat3(shadows.eye_to_world) * (P - light_position.xyz);
        vec3 a = abs(d);
        int face = (a.x >= a.y && a.x >= a.z) ? (d.x > 0.0 ? 0 : 1)
                 : (a.y >= a.z) ? (d.y > 0.0 ? 2 : 3)
                 : (d.z > 0.0 ? 4 : 5);
        layer += face;
    }
    ShadowLayer s = shadows.layers[layer];
    bool perspective = s.info.y > 0.5;
    vec4 c = s.eye_to_clip * vec4(P, 1.0);
    float w = perspective ? max(c.w, 1e-6) : 1.0;
    // A texel's footprint at P, and the light's slope across it.
    float texel = s.info.x * w;
    float cos_t = clamp(dot(N, L), 0.0, 1.0);
    float sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    float tan_t = min(sin_t / max(cos_t, 1e-4), 8.0);
    float kernel = SHADOW_PCF ? 2.0 : 0.5; // texels from the centre a lookup reaches
    // Displaced along the normal, then compared nearer by what the slope
    // can take the surface towards the light within the lookup's reach.
    vec3 Q = P + N * (texel * (0.5 + sin_t));
    vec4 q = s.eye_to_clip * vec4(Q, 1.0);
    float qw = perspective ? max(q.w, 1e-6) : 1.0;
    float bias_world = texel * (0.5 + kernel * tan_t);
    float near = s.info.z;
    float far = s.info.w;
    float bias = perspective
        ? bias_world * near * far / ((far - near) * qw * qw)
        : bias_world / (far - near);
    vec2 uv = q.xy / qw * 0.5 + 0.5;
    float depth = q.z / qw - bias;
    vec2 size = vec2(textureSize(shadow_maps, 0).xy);
    if (!SHADOW_PCF) {
        // One comparison: the texel's centre, so filtering reads it alone.
        uv = (floor(uv * size) + 0.5) / size;
        return texture(shadow_maps, vec4(uv, float(layer), depth));
    }
    float lit = 0.0;
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            lit += texture(shadow_maps, vec4(uv + vec2(x, y) / size, float(layer), depth));
        }
    }
    return lit / 9.0;
}
#endif
