// Slot "classify", pre-classification variant.
//
// Same contract as classify_post.glsl. u_classified is a 4-channel float32
// texture holding the opacity-weighted classified voxels (sigma_t, sigma_t r,
// sigma_t g, sigma_t b) (the CPU's volkit.classify.weighted_volume with the
// tabulated transfer function); both are reconstructed and Lv is their ratio
// (Wittenbrink, Malzbender and Goss 1998), so a transparent voxel adds no colour.
// CPU twin: volkit.classify.pre. Clipped at 0 like the CPU: Catmull-Rom's
// negative lobes would otherwise give sigma_t < 0 and T > 1; the ratio is capped
// at the voxels' largest Lv (u_emission_max, volkit.classify.emission_bound).
uniform vec3 u_emission_max;

void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    value = u_value_offset + u_value_scale * reconstruct_volume(g);
    vec4 o = max(reconstruct(u_classified, g), vec4(0.0));
    sigma_t = o.x;
    Lv = o.x > 0.0 ? min(o.yzw / o.x, u_emission_max) : vec3(0.0);
}
