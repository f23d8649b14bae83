// Slot "classify", pre-classification variant.
//
// Same contract as classify_post.glsl. u_classified is a 4-channel float32
// texture holding transfer(value) of every voxel, (sigma_t, r, g, b) (the
// CPU's volkit.classify.classified_volume with the tabulated transfer
// function); the optical properties themselves are reconstructed.
// CPU twin: volkit.classify.pre. Clipped at 0 like the CPU: Catmull-Rom's
// negative lobes would otherwise give sigma_t < 0 and T > 1.
void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    value = u_value_offset + u_value_scale * reconstruct_volume(g);
    vec4 o = max(reconstruct(u_classified, g), vec4(0.0));
    sigma_t = o.x;
    Lv = o.yzw;
}
