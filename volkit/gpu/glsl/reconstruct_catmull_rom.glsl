// Slot "reconstruct", the higher-order filter: tricubic Catmull-Rom.
//
// Same contract as reconstruct_trilinear.glsl. 4 x 4 x 4 texel fetches
// around the cell, clamp-to-edge at the border, weights of
// volkit.reconstruct.catmull_rom_weights (E. Catmull, R. Rom, "A class of
// local interpolating splines", 1974). Interpolating, C1, exact for
// quadratics; may overshoot the sample range.
// CPU twin: volkit.reconstruct.catmull_rom.
vec4 catmull_rom_weights(float t) {
    float t2 = t * t, t3 = t2 * t;
    return 0.5 * vec4(-t3 + 2.0 * t2 - t, 3.0 * t3 - 5.0 * t2 + 2.0, -3.0 * t3 + 4.0 * t2 + t, t3 - t2);
}

vec4 reconstruct(sampler3D tex, vec3 g) {
    if (!inside_grid(g)) return vec4(0.0);
    vec3 gc = clamp(g, vec3(0.0), vec3(u_shape - 1));
    ivec3 i0 = min(ivec3(floor(gc)), u_shape - 2);
    vec3 t = gc - vec3(i0);
    vec4 wx = catmull_rom_weights(t.x), wy = catmull_rom_weights(t.y), wz = catmull_rom_weights(t.z);
    vec4 sum = vec4(0.0);
    for (int a = 0; a < 4; ++a) {
        int ix = clamp(i0.x + a - 1, 0, u_shape.x - 1);
        for (int b = 0; b < 4; ++b) {
            int iy = clamp(i0.y + b - 1, 0, u_shape.y - 1);
            float wab = wx[a] * wy[b];
            for (int c = 0; c < 4; ++c) {
                int iz = clamp(i0.z + c - 1, 0, u_shape.z - 1);
                sum += (wab * wz[c]) * texelFetch(tex, ivec3(ix, iy, iz), 0);
            }
        }
    }
    return sum;
}
