// intersect_box.glsl: the slab-method ray/box intersection.
//
// CPU twin: volkit.march.intersect_box. t_enter clamped to 0, a zero direction
// component constrains nothing inside its slab.
void intersect_box(vec3 o, vec3 d, out float t_enter, out float t_exit) {
    float near = -3.0e38, far = 3.0e38;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (o[a] < u_lower[a] || o[a] > u_upper[a]) { near = 3.0e38; far = -3.0e38; }
        } else {
            float t0 = (u_lower[a] - o[a]) / d[a];
            float t1 = (u_upper[a] - o[a]) / d[a];
            near = max(near, min(t0, t1));
            far = min(far, max(t0, t1));
        }
    }
    t_enter = max(near, 0.0);
    t_exit = far;
}
