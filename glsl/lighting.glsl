// The lecture's "Complete OpenGL Lighting Formula", written once for both the
// per-vertex (flat, Gouraud) and the per-fragment (Phong) path:
//
//   colour = emission_m + global_ambient * ambient_m
//          + sum_i att_i * spot_i * [ ambient_l * ambient_m
//                                   + max(N.L, 0) * diffuse_l * diffuse_m
//                                   + (N.L > 0 ? max(N.H, 0)^shininess : 0) * specular_l * specular_m ]
//
// Everything is in eye space. The CPU reference (src/reference) mirrors this
// function line for line in f64; change both together.
//
// Guards, so that no NaN or Inf reaches a pixel:
// - safe_normalize(0) is 0: a zero-length normal, or a light at the surface
//   point, gives N.L = 0, so only the ambient terms remain;
// - spec_pow(x, 0) = 1 (the GL convention 0^0 = 1) and spec_pow(x <= 0, n > 0) = 0,
//   so shininess 0 and L = -V (H = 0) are finite;
// - attenuation: min(1 / denominator, 1), written so a zero denominator gives 1.

#define MAX_LIGHTS 16

// Specialization constants: what a pipeline models is fixed when it is built.
layout(constant_id = 0) const int LIGHT_COUNT = 1;
layout(constant_id = 1) const bool SPECULAR_PHONG = false; // false: Blinn-Phong (N.H)
layout(constant_id = 2) const bool LOCAL_VIEWER = true;
// The general (unspecialised) pipeline reads its light count from the push
// constants and handles every kind of light; a specialised one has the count
// as LIGHT_COUNT and compiles out the kinds the scene does not use.
layout(constant_id = 8) const bool GENERAL = false;
layout(constant_id = 9) const bool ANY_POSITIONAL = true;
layout(constant_id = 10) const bool ANY_SPOT = true;
// The draw's first light: a constant, so that lights are read at fixed offsets.
layout(constant_id = 11) const int FIRST_LIGHT = 0;

// A draw lit by one light can have that light's values as constants too
// (CONST_LIGHT): they fold into the shader, and ATTENUATED and LIGHT_AMBIENT
// (set on the CPU, since float comparisons cannot be specialization-constant
// expressions) compile out the attenuation and the light's ambient term
// where they are 1 and 0. The values are the frame's own (src/light.rs
// GpuLight), so the result is the same as reading them.
layout(constant_id = 14) const bool CONST_LIGHT = false;
layout(constant_id = 15) const bool ATTENUATED = true;
layout(constant_id = 16) const bool LIGHT_AMBIENT = true;
layout(constant_id = 17) const float L_POS_X = 0.0;
layout(constant_id = 18) const float L_POS_Y = 0.0;
layout(constant_id = 19) const float L_POS_Z = 0.0;
layout(constant_id = 20) const float L_POS_W = 0.0;
layout(constant_id = 21) const float L_AMBIENT_R = 0.0;
layout(constant_id = 22) const float L_AMBIENT_G = 0.0;
layout(constant_id = 23) const float L_AMBIENT_B = 0.0;
layout(constant_id = 24) const float L_DIFFUSE_R = 0.0;
layout(constant_id = 25) const float L_DIFFUSE_G = 0.0;
layout(constant_id = 26) const float L_DIFFUSE_B = 0.0;
layout(constant_id = 27) const float L_SPECULAR_R = 0.0;
layout(constant_id = 28) const float L_SPECULAR_G = 0.0;
layout(constant_id = 29) const float L_SPECULAR_B = 0.0;
layout(constant_id = 30) const float L_SPOT_X = 0.0;
layout(constant_id = 31) const float L_SPOT_Y = 0.0;
layout(constant_id = 32) const float L_SPOT_Z = 0.0;
layout(constant_id = 33) const float L_SPOT_W = 0.0;
layout(constant_id = 34) const float L_ATT_C = 0.0;
layout(constant_id = 35) const float L_ATT_L = 0.0;
layout(constant_id = 36) const float L_ATT_Q = 0.0;
layout(constant_id = 37) const float L_ATT_E = 0.0;

struct Light {
    vec4 position;    // eye space; w = 0: directional, xyz = unit vector towards the light
    vec4 ambient;
    vec4 diffuse;
    vec4 specular;
    vec4 spot;        // xyz: eye-space unit cone axis; w: cos(cutoff), or -2 for "not a spot"
    vec4 attenuation; // kc, kl, kq, spot exponent
};

layout(std140, set = 0, binding = 0) uniform Frame {
    vec4 global_ambient;
    Light lights[MAX_LIGHTS];
} frame;

// Per-draw push constants, 96 of the 128 bytes every device offers: the
// material (the "push-constant material table") and which of the frame's
// lights the draw uses (frame.lights[first_light .. first_light + LIGHT_COUNT]).
layout(push_constant) uniform Draw {
    vec4 ambient;  // w: specular exponent (the table's shininess * 128)
    vec4 diffuse;
    vec4 specular;
    vec4 emission;
    uvec4 lights;  // x: first light, y: light count (read by the general pipeline), z: object,
                   // w: 1 if shadows fall on the object (the shadow pass: its layer)
    vec4 optics;   // reflect, refract, ior, the method (src/optics.rs codes; glsl/optics.glsl)
} draw;

#include "shadows.glsl"

Light constant_light() {
    Light l;
    l.position = vec4(L_POS_X, L_POS_Y, L_POS_Z, L_POS_W);
    l.ambient = vec4(L_AMBIENT_R, L_AMBIENT_G, L_AMBIENT_B, 0.0);
    l.diffuse = vec4(L_DIFFUSE_R, L_DIFFUSE_G, L_DIFFUSE_B, 0.0);
    l.specular = vec4(L_SPECULAR_R, L_SPECULAR_G, L_SPECULAR_B, 0.0);
    l.spot = vec4(L_SPOT_X, L_SPOT_Y, L_SPOT_Z, L_SPOT_W);
    l.attenuation = vec4(L_ATT_C, L_ATT_L, L_ATT_Q, L_ATT_E);
    return l;
}

vec3 safe_normalize(vec3 v) {
    float len2 = dot(v, v);
    return len2 > 1e-30 ? v * inversesqrt(len2) : vec3(0.0);
}

float spec_pow(float x, float n) {
    if (n == 0.0) {
        return 1.0;
    }
    return x > 0.0 ? pow(x, n) : 0.0;
}

// A draw's material, with the terms that do not depend on the lights summed
// (base: emission + global ambient * ambient).
struct Material {
    vec3 base;
    vec3 ambient;
    vec3 diffuse;
    vec3 specular;
    float exponent;
};

// The draw's material: from the push constants, or in a Phong fragment from
// the flat inputs its vertex stage wrote with this function (interface.glsl).
Material draw_material() {
#if defined(MATERIAL_FROM_VERTEX)
    return Material(v_base, v_ambient, v_diffuse, v_specular.rgb, v_specular.w);
#else
    return Material(draw.emission.rgb + frame.global_ambient.rgb * draw.ambient.rgb,
                    draw.ambient.rgb, draw.diffuse.rgb, draw.specular.rgb, draw.ambient.w);
#endif
}

// Texture maps modulate the material's terms (OpenGL's GL_MODULATE with a
// separate specular colour, a map for each term): the diffuse map its
// ambient and diffuse colours, the specular map its specular colour, the
// emission map its emission. Vertex colours replace the ambient and
// diffuse (the draw's ambient and diffuse are then white, and the colour
// multiplies what they light, glColorMaterial(GL_AMBIENT_AND_DIFFUSE)).
// Either way the sum is kept APART: the ambient and diffuse terms, the
// specular ones, and the emission (the fragment adds draw.emission).
// Only the MAPPED variants (build.rs) have their code: the others, as
// without ADVANCED, give a driver nothing to parse and optimise away.
#if defined(MAPPED)
layout(constant_id = 46) const bool TEXTURED = false; // a diffuse map
layout(constant_id = 47) const bool VERTEX_COLORS = false;
layout(constant_id = 48) const bool SPECULAR_MAPPED = false;
layout(constant_id = 49) const bool EMISSION_MAPPED = false;
#else
const bool TEXTURED = false;
const bool VERTEX_COLORS = false;
const bool SPECULAR_MAPPED = false;
const bool EMISSION_MAPPED = false;
#endif
// Some map: the fragment combines the terms.
const bool ANY_MAP = TEXTURED || SPECULAR_MAPPED || EMISSION_MAPPED;
const bool APART = ANY_MAP || VERTEX_COLORS;

// The formula's sum, unclamped, at eye-space point P with unit (or zero)
// normal N. With `split` (a per-vertex draw that shadows fall on), the direct
// terms of the first four shadow-casting lights go to `parts` (a column
// each) instead, for the fragment to scale by their visibility; else a
// Phong fragment looks its shadows up here. With APART, the result and
// `parts` hold the ambient and diffuse terms only, `rest` and `rest_parts`
// the specular ones, and the emission is in neither.
vec3 light_sum_apart(vec3 P, vec3 N, bool split, out mat4x3 parts, out vec3 rest,
                     out mat4x3 rest_parts) {
    parts = mat4x3(0.0);
    rest_parts = mat4x3(0.0);
    int slot = 0;
    vec3 V = LOCAL_VIEWER ? safe_normalize(-P) : vec3(0.0, 0.0, 1.0);
    Material m = draw_material();
    vec3 color = APART ? frame.global_ambient.rgb * m.ambient : m.base;
    rest = vec3(0.0);
    int count = GENERAL ? int(draw.lights.y) : LIGHT_COUNT;
    for (int i = 0; i < count; ++i) {
        Light light;
        if (CONST_LIGHT) {
            light = constant_light();
        } else {
            light = frame.lights[GENERAL ? int(draw.lights.x) + i : FIRST_LIGHT + i];
        }
        vec3 L;
        float att = 1.0;
        float spot = 1.0;
        if ((!GENERAL && !ANY_POSITIONAL) || light.position.w == 0.0) {
            L = light.position.xyz;
        } else {
            vec3 to_light = light.position.xyz - P;
            L = safe_normalize(to_light);
            if (!CONST_LIGHT || ATTENUATED) {
                float d = length(to_light);
                float denominator = light.attenuation.x + light.attenuation.y * d + light.attenuation.z * d * d;
                att = denominator > 1.0 ? 1.0 / denominator : 1.0;
            }
            if ((GENERAL || ANY_SPOT) && light.spot.w >= -1.0) {
                float c = dot(-L, light.spot.xyz);
                spot = c >= light.spot.w ? spec_pow(max(c, 0.0), light.attenuation.w) : 0.0;
            }
        }
        float n_dot_l = dot(N, L);
        vec3 term = (!CONST_LIGHT || LIGHT_AMBIENT) ? light.ambient.rgb * m.ambient : vec3(0.0);
        vec3 rest_term = vec3(0.0);
        int index = GENERAL ? int(draw.lights.x) + i : FIRST_LIGHT + i;
        bool shadowed = SHADOWS && draw.lights.w != 0u && light_casts_shadows(index);
        if (split && shadowed && slot < 4) {
            // Its direct terms, for the fragment to scale by its visibility.
            if (n_dot_l > 0.0) {
                float s = SPECULAR_PHONG ? dot(reflect(-L, N), V) : dot(N, safe_normalize(L + V));
                vec3 diffuse = n_dot_l * light.diffuse.rgb * m.diffuse;
                vec3 specular = spec_pow(s, m.exponent) * light.specular.rgb * m.specular;
                if (APART) {
                    parts[slot] = (att * spot) * diffuse;
                    rest_parts[slot] = (att * spot) * specular;
                } else {
                    parts[slot] = (att * spot) * (diffuse + specular);
                }
            }
            ++slot;
        } else if (n_dot_l > 0.0) {
            float s = SPECULAR_PHONG ? dot(reflect(-L, N), V) : dot(N, safe_normalize(L + V));
            vec3 diffuse = n_dot_l * light.diffuse.rgb * m.diffuse;
            vec3 specular = spec_pow(s, m.exponent) * light.specular.rgb * m.specular;
            float seen = 1.0;
            if (shadowed && !split) {
                // In shadow, the light's diffuse and specular terms are dropped.
                seen = shadow_visibility(index, light.position, P, N, L, int(draw.lights.z));
            }
            if (APART) {
                term += seen * diffuse;
                rest_term = seen * specular;
            } else if (shadowed && !split) {
                term += seen * (diffuse + specular);
            } else {
                term += diffuse;
                term += specular;
            }
        }
        color += (att * spot) * term;
        if (APART) {
            rest += (att * spot) * rest_term;
        }
    }
    return color;
}

// `light_sum_apart` summed whole.
vec3 light_sum(vec3 P, vec3 N, bool split, out mat4x3 parts) {
    vec3 rest;
    mat4x3 rest_parts;
    vec3 c = light_sum_apart(P, N, split, parts, rest, rest_parts);
    if (APART) {
        parts += rest_parts;
        c += rest + draw.emission.rgb;
    }
    return c;
}

// P: eye-space position; N: eye-space unit normal (or zero).
vec3 light_model(vec3 P, vec3 N) {
    mat4x3 unused;
    return clamp(light_sum(P, N, false, unused), 0.0, 1.0);
}

// The visibility-scaled direct terms a per-vertex draw's fragment adds
// (`light_sum_apart` with `split`), at eye-space point P with unit normal
// N: of `parts`, and with APART of `rest_parts` into `rest`, each light's
// visibility found once.
vec3 shadowed_terms_apart(vec3 P, vec3 N, mat4x3 parts, mat4x3 rest_parts, out vec3 rest) {
    vec3 sum = vec3(0.0);
    rest = vec3(0.0);
    int slot = 0;
    int count = GENERAL ? int(draw.lights.y) : LIGHT_COUNT;
    for (int i = 0; i < count && slot < 4; ++i) {
        int index = GENERAL ? int(draw.lights.x) + i : FIRST_LIGHT + i;
        if (!light_casts_shadows(index)) {
            continue;
        }
        Light light;
        if (CONST_LIGHT) {
            light = constant_light();
        } else {
            light = frame.lights[index];
        }
        vec3 L = light.position.w == 0.0 ? light.position.xyz : safe_normalize(light.position.xyz - P);
        float seen = shadow_visibility(index, light.position, P, N, L, int(draw.lights.z));
        sum += seen * parts[slot];
        if (APART) {
            rest += seen * rest_parts[slot];
        }
        ++slot;
    }
    return sum;
}
