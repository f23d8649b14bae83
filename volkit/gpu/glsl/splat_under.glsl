// splat_under.glsl: composite one sheet under the image so far (front to back).
//
// The target holds (L, 1 - T). With the blend factors (ONE_MINUS_DST_ALPHA, ONE) this
// fragment's (C, min(A, 1)) becomes L += T C and 1 - T += T min(A, 1), i.e.
// T *= 1 - min(A, 1): the numpy loop's L += T * sheet_c; T *= 1 - min(sheet_a, 1).
uniform sampler2D u_sheet;
out vec4 out_image;
void main() {
    vec4 s = texelFetch(u_sheet, ivec2(gl_FragCoord.xy), 0);
    out_image = vec4(s.rgb, min(s.a, 1.0));
}
