// iso_hit.glsl: the first crossing of value = level along a ray, and the value's gradient there.
//
// CPU twin: volkit.iso.isosurface_hit (the crossing), volkit.iso._field_gradient (the gradient).
//
// iso_crossing samples o + t d at t0 + k u_step, k = 0 .. n (the last at t1); the
// first pair of samples on opposite sides of the level (or a sample on it) brackets
// the crossing, which `iterations` bisections shrink; t_hit is the bracket's middle.
// Included by march_isosurface.glsl and march_iso_medium.glsl.
float iso_value(vec3 p) {
    float value, sigma_t;
    vec3 Lv;
    classify((p - u_origin) * u_inv_spacing, value, sigma_t, Lv);
    return value;
}

bool iso_crossing(vec3 o, vec3 d, float t0, float t1, int n, float level, int iterations, out float t_hit) {
    t_hit = t1;
    if (n <= 0) return false;
    float a = 0.0, b = 0.0;
    bool hit = false;
    float prev = iso_value(o + t0 * d) - level;
    for (int k = 1; k <= n; ++k) {
        float t = min(t0 + float(k) * u_step, t1);
        float cur = iso_value(o + t * d) - level;
        if (sign(cur) != sign(prev) || cur == 0.0) {
            hit = true;
            a = min(t0 + float(k - 1) * u_step, t1);
            b = t;
            break;
        }
        prev = cur;
    }
    if (!hit) return false;
    float fa = iso_value(o + a * d) - level;
    for (int i = 0; i < iterations; ++i) {
        float m = 0.5 * (a + b);
        float fm = iso_value(o + m * d) - level;
        if (sign(fm) == sign(fa)) { a = m; fa = fm; } else { b = m; }
    }
    t_hit = 0.5 * (a + b);
    return true;
}

// Central differences of the value over h (world units) on each axis.
vec3 iso_gradient(vec3 p, float h) {
    return vec3(iso_value(p + vec3(h, 0, 0)) - iso_value(p - vec3(h, 0, 0)),
                iso_value(p + vec3(0, h, 0)) - iso_value(p - vec3(0, h, 0)),
                iso_value(p + vec3(0, 0, h)) - iso_value(p - vec3(0, 0, h))) / (2.0 * h);
}
