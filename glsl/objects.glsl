// The per-object matrices (src/renderer.rs GpuObject), indexed by the push
// constant draw.lights.z and read by mesh.vert; and the camera's kind, which
// both stages of a ray-cast sphere need.

struct Object {
    mat4 mvp;
    mat4 model_view;
    mat4 normal_matrix; // upper 3x3 used
    mat4 inverse_model_view;
};

layout(std430, set = 0, binding = 1) readonly buffer Objects {
    Object objects[];
};

// The camera's kind decides a ray-cast sphere's rays (set with the pipeline).
layout(constant_id = 12) const bool ORTHOGRAPHIC = false;
// Back faces are culled: a ray-cast sphere's far (inner) side is not drawn.
layout(constant_id = 13) const bool CULL_BACK = true;
