// Slot "transfer", hardware variant: the texture unit's linear filter.
//
// Same contract as transfer_table.glsl. Texel centre j sits at texture
// coordinate (j + 0.5) / n, so the data value maps to
// (f + 0.5) / n with f in [0, n - 1]. Exact up to the texture unit's
// interpolation weights (8-bit fixed point on NVIDIA hardware).
vec4 transfer(float value) {
    float f = clamp((value - u_domain.x) * u_table_scale, 0.0, float(u_table_size - 1));
    return texture(u_transfer, vec2((f + 0.5) * (1.0 / float(u_table_size)), 0.5));
}
