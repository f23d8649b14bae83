// splat_frag.glsl: the footprint of one splat at one pixel, added into the sheet buffer.
//
// w = exp(-|pixel - centre|^2 / (2 s^2)) / (2 pi f^2) with f = s / (projected voxel spacing),
// the footprint normalised to integrate to one voxel; the sheet accumulates (w a rgb, w a)
// with additive blending, as np.add.at does on the CPU.
in vec2 v_center;
flat in float v_sigma;
flat in float v_alpha;
flat in vec3 v_rgb;
uniform ivec2 u_size;
uniform float u_norm;  // 1 / (2 pi footprint^2)
out vec4 out_sheet;
void main() {
    vec2 px = vec2(floor(gl_FragCoord.x), float(u_size.y - 1) - floor(gl_FragCoord.y));
    vec2 d = px - v_center;
    float w = exp(-dot(d, d) / (2.0 * v_sigma * v_sigma)) * u_norm;
    out_sheet = vec4(w * v_alpha * v_rgb, w * v_alpha);
}
