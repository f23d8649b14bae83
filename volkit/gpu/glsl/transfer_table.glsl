// Slot "transfer": the transfer-function lookup, value -> (sigma_t, r, g, b).
//
// Contract:
//     vec4 transfer(float value)
// value is the data value in the units of the scene's transfer domain.
// Returns (sigma_t, Lv.r, Lv.g, Lv.b). u_transfer is a one-row texture of
// u_table_size texels (texel (j, 0)), transfer.table(n): texel j holds the function at
// domain[0] + j / (n - 1) * (domain[1] - domain[0]).
//
// Default (manual): the piecewise-linear interpolation between the two
// neighbouring texels computed in float32 from texelFetch, clamped to the
// end texels outside the domain (u_table_scale = (n - 1) / (hi - lo)):
// exactly what np.interp does on the CPU
// with transfer.tabulate(n) (no hardware filtering weights involved).
vec4 transfer(float value) {
    float f = clamp((value - u_domain.x) * u_table_scale, 0.0, float(u_table_size - 1));
    int j = min(int(floor(f)), u_table_size - 2);
    float w = f - float(j);
    vec4 a = texelFetch(u_transfer, ivec2(j, 0), 0);
    vec4 b = texelFetch(u_transfer, ivec2(j + 1, 0), 0);
    return (1.0 - w) * a + w * b;
}
