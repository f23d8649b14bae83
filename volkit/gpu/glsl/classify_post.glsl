// Slot "classify": optical properties at a sample (slide 25).
//
// Contract:
//     void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv)
// g is the sample's continuous grid coordinate, (p - origin) / spacing,
// with node i at g = i. Sets the reconstructed data value, the extinction
// and the volume radiance. Uses the "reconstruct" and "transfer" slots:
// reconstruct_volume(g) is the scalar volume's texel value at g, the same
// as reconstruct(u_volume, g).r (faster with the shipped trilinear).
//
// Post-classification (default): reconstruct the value, then look it up.
// u_volume holds normalised texels; value = u_value_offset + u_value_scale * texel.
// CPU twin: volkit.classify.post.
void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    value = u_value_offset + u_value_scale * reconstruct_volume(g);
    vec4 o = transfer(value);
    sigma_t = o.x;
    Lv = o.yzw;
}
