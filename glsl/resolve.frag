#version 450
// The multisampled colour resolved: each pixel the mean of its samples,
// rounded to the nearest of the target format's levels, ties to even (src/vk/resolve.rs
// says why shadelab resolves here rather than through the render pass).

layout(constant_id = 0) const int SAMPLES = 4;
// The largest value of each channel in the target format (2^bits - 1).
layout(constant_id = 1) const float LEVELS_R = 255.0;
layout(constant_id = 2) const float LEVELS_G = 255.0;
layout(constant_id = 3) const float LEVELS_B = 255.0;
layout(constant_id = 4) const float LEVELS_A = 255.0;

layout(input_attachment_index = 0, set = 0, binding = 0) uniform subpassInputMS samples;

layout(location = 0) out vec4 out_color;

void main() {
    vec4 sum = vec4(0.0);
    for (int i = 0; i < SAMPLES; ++i) {
        sum += subpassLoad(samples, i);
    }
    vec4 levels = vec4(LEVELS_R, LEVELS_G, LEVELS_B, LEVELS_A);
    // The nearest level, ties to even (round() leaves ties to the driver); a
    // level converts to itself, whichever way the driver rounds.
    out_color = roundEven(clamp(sum / float(SAMPLES), 0.0, 1.0) * levels) / levels;
}
