// Slot "classify", pre-integrated variant (Engel, Kraus and Ertl 2001).
//
// CPU twin: volkit.preintegrate.Preintegrated (points) and volkit.preintegrate.lookup (segments).
// Same contract as classify_post.glsl for points (a zero-length segment is
// post-classification), plus the segment lookup the pre-integrated rule
// (march_preintegrated.glsl) composites:
//     float classify_value(vec3 g)      the data value at grid point g
//     void  classify_segment(float front, float back, float dt, out float sigma_t, out vec3 Lv)
// u_preintegrated is volkit.preintegrate.preintegration_table as an n x 2n
// float texture: texel (j, i) = (sigma[i, j], emission[i, j, 0]) for the node
// pair (i, j), texel (j, n + i) = (0, emission[i, j, 1] - emission[i, j, 0]),
// the self-attenuation correction at length u_pi_step. sigma_t is the
// integral of the transfer function's sigma_t over the value span divided by
// the span (the cells the span cuts in closed form, whole cells from the
// table), the colour the integral of sigma_t Lv over it divided by that of
// sigma_t, plus dt / u_pi_step times the bilinearly read correction.
// In a lit scene (VOLKIT_LIGHTS) rows 2n .. 4n hold volkit.preintegrate.albedo_table
// the same way, read by classify_segment_albedo (the segment's weighted mean albedo).
uniform sampler2D u_preintegrated;
uniform int u_pi_n;       // nodes per value axis
uniform float u_pi_step;  // the length of the correction layer

void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    value = u_value_offset + u_value_scale * reconstruct_volume(g);
    vec4 o = transfer(value);
    sigma_t = o.x;
    Lv = o.yzw;
}

float classify_value(vec3 g) {
    return u_value_offset + u_value_scale * reconstruct_volume(g);
}

vec4 pi_fetch(int i, int j, int layer) {  // layers 0, 1: the emission table; 2, 3: the albedo table
    return texelFetch(u_preintegrated, ivec2(j, i + layer * u_pi_n), 0);
}

// The integrals of sigma_t and sigma_t Lv over w in [w0, w1] of cell i (both linear there), per cell width.
void pi_cell(int layer, int i, float w0, float w1, inout float S, inout vec3 Q) {
    vec4 a = pi_fetch(i, i, layer);
    vec4 b = pi_fetch(i + 1, i + 1, layer);
    float ds = b.x - a.x;
    vec3 de = b.yzw - a.yzw;
    float d = w1 - w0, m = 0.5 * (w0 + w1), q = (w0 * w0 + w0 * w1 + w1 * w1) / 3.0;
    S += d * (a.x + ds * m);
    Q += d * (a.x * a.yzw + (a.x * de + ds * a.yzw) * m + (ds * de) * q);
}

// The segment of table `layer` (0: emission, 2: albedo) from value front to back over length dt.
void pi_segment(int layer, float front, float back, float dt, out float sigma_t, out vec3 Lv) {
    float top = float(u_pi_n - 1);
    float scale = top / (u_domain.y - u_domain.x);
    float fa = (min(front, back) - u_domain.x) * scale, fb = (max(front, back) - u_domain.x) * scale;
    float ca = clamp(fa, 0.0, top), cb = clamp(fb, 0.0, top);
    int ia = min(int(floor(ca)), u_pi_n - 2), ib = min(int(floor(cb)), u_pi_n - 2);
    float wa = ca - float(ia), wb = cb - float(ib);
    float S = 0.0;
    vec3 Q = vec3(0.0);
    if (ia == ib) {
        pi_cell(layer, ia, wa, wb, S, Q);
    } else {
        pi_cell(layer, ia, wa, 1.0, S, Q);
        if (ib > ia + 1) {  // the whole cells between, from the node table
            vec4 t = pi_fetch(ia + 1, ib, layer);
            float whole = float(ib - ia - 1) * t.x;
            S += whole;
            Q += whole * t.yzw;
        }
        pi_cell(layer, ib, 0.0, wb, S, Q);
    }
    // the parts outside the domain take the end nodes (the transfer function clamps)
    vec4 first = pi_fetch(0, 0, layer), last = pi_fetch(u_pi_n - 1, u_pi_n - 1, layer);
    float below = max(min(fb, 0.0) - fa, 0.0), above = max(fb - max(fa, top), 0.0);
    S += below * first.x + above * last.x;
    Q += (below * first.x) * first.yzw + (above * last.x) * last.yzw;
    // the transfer function at the span's middle, for a zero span
    float mc = clamp(0.5 * (fa + fb), 0.0, top);
    int im = min(int(floor(mc)), u_pi_n - 2);
    float wm = mc - float(im);
    vec4 point = (1.0 - wm) * pi_fetch(im, im, layer) + wm * pi_fetch(im + 1, im + 1, layer);
    float span = fb - fa;
    sigma_t = span > 0.0 ? S / span : point.x;
    vec3 zero = S > 0.0 ? Q / S : point.yzw;
    // the self-attenuation correction, bilinear in (front, back), linear in dt
    float fi = clamp((front - u_domain.x) * scale, 0.0, top), fj = clamp((back - u_domain.x) * scale, 0.0, top);
    int i0 = min(int(floor(fi)), u_pi_n - 2), j0 = min(int(floor(fj)), u_pi_n - 2);
    float wi = fi - float(i0), wj = fj - float(j0);
    vec3 c0 = (1.0 - wj) * pi_fetch(i0, j0, layer + 1).yzw + wj * pi_fetch(i0, j0 + 1, layer + 1).yzw;
    vec3 c1 = (1.0 - wj) * pi_fetch(i0 + 1, j0, layer + 1).yzw + wj * pi_fetch(i0 + 1, j0 + 1, layer + 1).yzw;
    float f = clamp(dt / u_pi_step, 0.0, 1.0);
    Lv = max(zero + f * ((1.0 - wi) * c0 + wi * c1), vec3(0.0));
}

void classify_segment(float front, float back, float dt, out float sigma_t, out vec3 Lv) {
    pi_segment(0, front, back, dt, sigma_t, Lv);
}

#ifdef VOLKIT_LIGHTS
// The segment's sigma_t-weighted, self-attenuated mean albedo (CPU twin: volkit.preintegrate.albedo_table).
vec3 classify_segment_albedo(float front, float back, float dt) {
    float sigma_t;
    vec3 a;
    pi_segment(2, front, back, dt, sigma_t, a);
    return a;
}
#endif
