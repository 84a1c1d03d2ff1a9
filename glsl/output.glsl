// Colour space and colour depth, applied to every fragment's lighting result
// before it is stored: sRGB encoding, ordered dithering, and rounding to the
// format's levels. Mirrored by src/quantize.rs; change both together.

layout(constant_id = 3) const bool ENCODE_SRGB = false;
layout(constant_id = 4) const bool DITHER = false;
// The largest value of R, G and B in the target format (2^bits - 1).
layout(constant_id = 5) const float LEVELS_R = 255.0;
layout(constant_id = 6) const float LEVELS_G = 255.0;
layout(constant_id = 7) const float LEVELS_B = 255.0;

// The sRGB transfer function (IEC 61966-2-1), linear -> encoded.
vec3 srgb_encode(vec3 c) {
    vec3 lo = 12.92 * c;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(lo, hi, greaterThan(c, vec3(0.0031308)));
}

// The 4x4 Bayer matrix as a threshold in (0, 1).
float bayer4(ivec2 p) {
    const float m[16] = float[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    return (m[(p.y & 3) * 4 + (p.x & 3)] + 0.5) / 16.0;
}

vec3 finish(vec3 c) {
    vec3 levels = vec3(LEVELS_R, LEVELS_G, LEVELS_B);
    if (ENCODE_SRGB) {
        c = srgb_encode(c);
    }
    if (DITHER) {
        // Up to half a level either way: ordered dithering before rounding.
        c += (bayer4(ivec2(gl_FragCoord.xy)) - 0.5) / levels;
    }
    // Round to the format's levels here: Vulkan lets the UNORM conversion take
    // either of the two nearest levels (lavapipe does not always round to
    // nearest for packed formats), but an exact level converts to itself.
    // 8 bits undithered need no help: that conversion rounds to nearest.
    if (DITHER || levels != vec3(255.0)) {
        c = round(clamp(c, 0.0, 1.0) * levels) / levels;
    }
    return c;
}
