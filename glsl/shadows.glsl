// Shadow maps (src/renderer/shadow plan, src/vk/upload.rs): one depth layer
// per directional or spot light, six (a cube's faces, +X -X +Y -Y +Z -Z) per
// point light, all of one size in one array. A surface point is looked up
// in its light's layer, displaced along its normal by about a texel's
// footprint (more at grazing light) and compared with a depth bias derived
// from the texel's footprint and the slope; PCF averages 3 x 3 bilinear
// comparisons (the fraction of a 4 x 4 texel neighbourhood that is lit).

// Some light of the frame casts shadows (the buffers are bound either way).
layout(constant_id = 38) const bool SHADOWS = false;
layout(constant_id = 39) const bool SHADOW_PCF = true;

struct ShadowLayer {
    mat4 eye_to_clip; // eye space -> the layer's clip space
    vec4 info;        // x: texel footprint (world units; per unit of w if perspective),
                      // y: 1 if perspective, z, w: the layer's near and far distances
};

layout(std430, set = 0, binding = 2) readonly buffer Shadows {
    mat4 eye_to_world;           // the camera's rotation back to world axes
    ivec4 light_layers[MAX_LIGHTS]; // x: first layer, y: layers (0: no shadow)
    ShadowLayer layers[];
} shadows;

layout(set = 0, binding = 3) uniform sampler2DArrayShadow shadow_maps;

// The fraction of light `index` (the frame's) that reaches eye-space point
// P with unit normal N, L the unit vector towards the light there.
float shadow_visibility(int index, vec3 light_position, vec3 P, vec3 N, vec3 L) {
    ivec4 ll = shadows.light_layers[index];
    if (ll.y == 0) {
        return 1.0;
    }
    int layer = ll.x;
    if (ll.y == 6) {
        // The cube face the light sees P through: the major axis of the
        // world-space direction from the light.
        vec3 d = mat3(shadows.eye_to_world) * (P - light_position);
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
