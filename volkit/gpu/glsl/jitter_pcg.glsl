// Slot "jitter": the per-pixel start offset u in [0, 1).
//
// Contract:
//     float jitter_offset(uint pixel_index, uint seed)
// pixel_index = y * W + x with row y counted from the TOP of the image (the
// CPU convention); seed is the render's seed. Called once per pixel, only
// when the render has a seed (u = 0 otherwise). The value must lie in
// [0, 1); it shifts the interval edges to e_k = t_enter + (k - u) * step.
//
// Default: volkit._render.jitter_offsets bit for bit, the PCG-RXS-M-XS hash
// (Jarzynski and Olano, "Hash Functions for GPU Rendering", JCGT 2020) in
// 32-bit unsigned arithmetic, keeping the top 24 bits so the result is an
// exact float32.
// CPU twin: volkit._render.jitter_offsets.
uint pcg_hash(uint x) {
    uint state = x * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

float jitter_offset(uint pixel_index, uint seed) {
    uint h = pcg_hash(pixel_index + pcg_hash(seed));
    return float(h >> 8u) * (1.0 / 16777216.0);
}
