#version 450
// The cost floor's fragments: one constant colour, no lighting (floor.vert).

layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(1.0);
}
