// Slot "classify", pre-classification variant.
//
// Same contract as classify_post.glsl. u_classified is a 4-channel float32
// texture holding transfer(value) of every voxel, (sigma_t, r, g, b) (the
// CPU's volkit.classify.classified_volume with the tabulated transfer
// function); the optical properties themselves are reconstructed.
// CPU twin: volkit.classify.pre.
void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    value = u_value_offset + u_value_scale * reconstruct_volume(g);
    vec4 o = reconstruct(u_classified, g);
    sigma_t = o.x;
    Lv = o.yzw;
}
