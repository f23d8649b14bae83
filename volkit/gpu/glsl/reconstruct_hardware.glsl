// Slot "reconstruct", hardware variant: the texture unit's trilinear filter.
//
// Same contract as reconstruct_trilinear.glsl. The textures are bound with
// GL_LINEAR filtering and clamp-to-edge; node i sits at the texel centre,
// texture coordinate (i + 0.5) / n (u_inv_shape = 1 / n). One texture() call, fast, but the
// weights are the texture unit's: NVIDIA GPUs use 8-bit fixed-point
// fractions (the error is measured in lesson 06 and benchmarks/bench_gpu.py).
vec4 reconstruct(sampler3D tex, vec3 g) {
    if (!inside_grid(g)) return vec4(0.0);
    return texture(tex, (g + 0.5) * u_inv_shape);
}
