// Slot "classify", 2D transfer-function variant (Kniss, Kindlmann and Hansen 2001).
//
// CPU twin: volkit.classify.post2d, with the table lookup volkit._transfer2d.lookup.
// Same contract as classify_post.glsl. The value is reconstructed as there; the
// gradient magnitude is the length of the reconstructed gradient volume
// (u_gradient: volkit.reconstruct.gradient_volume of the volume the GPU samples,
// central differences at the nodes, world units), read with the render's filter.
// u_transfer2d is TransferFunction2D.table(n, m) as an n x m float texture:
// texel (i, j) holds the function at value u_tf2d_lo.x + i / u_tf2d_scale.x and
// gradient magnitude u_tf2d_lo.y + j / u_tf2d_scale.y (u_tf2d_scale = (n - 1, m - 1)
// over the ranges); transfer2d() interpolates it bilinearly in float32 from
// texelFetch (along the value axis, then the gradient axis), clamped to the
// edge texels outside the ranges: the CPU's lookup on transfer.tabulate(n, m).
#define VOLKIT_GRADIENT_TEXTURE 1     // shade_phong.glsl reads the same texture and does not declare it again
uniform sampler3D u_gradient;    // (df/dx, df/dy, df/dz) per node
uniform sampler2D u_transfer2d;  // (sigma_t, r, g, b) per (value, |grad|) node
uniform ivec2 u_tf2d_size;       // (n, m) texels
uniform vec2 u_tf2d_lo;          // (domain lo, gradient_range lo)
uniform vec2 u_tf2d_scale;       // ((n - 1) / (hi - lo), (m - 1) / (ghi - glo))

vec4 transfer2d(float value, float gmag) {
    vec2 f = clamp((vec2(value, gmag) - u_tf2d_lo) * u_tf2d_scale, vec2(0.0), vec2(u_tf2d_size - 1));
    ivec2 ij = min(ivec2(floor(f)), u_tf2d_size - 2);
    vec2 w = f - vec2(ij);
    vec4 below = (1.0 - w.x) * texelFetch(u_transfer2d, ij, 0) + w.x * texelFetch(u_transfer2d, ij + ivec2(1, 0), 0);
    vec4 above = (1.0 - w.x) * texelFetch(u_transfer2d, ij + ivec2(0, 1), 0) + w.x * texelFetch(u_transfer2d, ij + ivec2(1, 1), 0);
    return (1.0 - w.y) * below + w.y * above;
}

void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    value = u_value_offset + u_value_scale * reconstruct_volume(g);
    float gmag = length(reconstruct(u_gradient, g).xyz);
    vec4 o = transfer2d(value, gmag);
    sigma_t = o.x;
    Lv = o.yzw;
}
