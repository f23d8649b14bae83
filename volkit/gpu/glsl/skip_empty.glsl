// skip_empty.glsl: exact empty-space skipping over bricks (VOLKIT_SKIP_EMPTY).
//
// CPU twin: volkit.accel.skip_empty (the same samples, those in empty bricks add exactly 0).
//
// u_occupancy has one texel per brick of u_brick^3 cells: 0 where every
// voxel the filter can touch from inside the brick (the brick plus a
// one-voxel apron) classifies to sigma_t = 0. A sample there adds
// T (1 - exp(0)) Lv = 0 and leaves T alone, so jumping over such samples
// changes nothing but the work: they still count as samples taken.
#ifdef VOLKIT_SKIP_EMPTY
uniform sampler3D u_occupancy;
uniform ivec3 u_bricks;
uniform int u_brick;

// The first interval after k whose midpoint may lie outside the empty brick around g,
// or k itself when the brick is occupied.
int skip_empty(vec3 g, vec3 g_enter, vec3 dg, int k, int n, float uj) {
    ivec3 b = clamp(ivec3(floor(g / float(u_brick))), ivec3(0), u_bricks - 1);
    if (texelFetch(u_occupancy, b, 0).r != 0.0) return k;
    vec3 lo = vec3(b * u_brick), hi = lo + float(u_brick);
    vec3 face = mix(lo, hi, greaterThan(dg, vec3(0.0)));
    vec3 tb = vec3(3.0e38);
    for (int a = 0; a < 3; ++a)
        if (dg[a] != 0.0) tb[a] = (face[a] - g_enter[a]) / dg[a];
    float t_out = min(min(tb.x, tb.y), tb.z);  // offset from t_enter where the ray leaves the brick
    // interval j > 0 has its midpoint at offset (j - u + 0.5) step (the last one earlier)
    float j = ceil(t_out / u_step + uj - 0.5);
    return int(clamp(j, float(k + 1), float(n)));
}
#endif
