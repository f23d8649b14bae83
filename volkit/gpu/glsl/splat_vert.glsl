// splat_vert.glsl: one instanced quad per voxel splat (the GPU twin of volkit.splat.render).
//
// Per instance: the voxel's projected centre (pixels, rows counted from the top),
// its footprint standard deviation s (pixels), the sheet's window half-width r,
// its opacity and colour. The quad covers the pixel centres round(centre) +- r,
// the window the numpy loop visits, so exactly the same pixels receive the splat.
in vec2 in_corner;   // (-1, -1) .. (1, 1)
in vec2 in_center;
in float in_sigma;
in float in_radius;
in float in_alpha;
in vec3 in_rgb;
uniform ivec2 u_size;
out vec2 v_center;
flat out float v_sigma;
flat out float v_alpha;
flat out vec3 v_rgb;
void main() {
    vec2 c = floor(in_center + 0.5);  // the nearest pixel (ties upwards, as the numpy loop rounds)
    vec2 p = c + in_corner * (in_radius + 0.5);  // pixel coordinates of the window's outer edge
    gl_Position = vec4(2.0 * (p.x + 0.5) / float(u_size.x) - 1.0, 1.0 - 2.0 * (p.y + 0.5) / float(u_size.y), 0.0, 1.0);
    v_center = in_center;
    v_sigma = in_sigma;
    v_alpha = in_alpha;
    v_rgb = in_rgb;
}
