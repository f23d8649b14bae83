// march_path.glsl: volumetric path tracing (delta tracking, next-event estimation).
//
// CPU twin: volkit.montecarlo.path_trace.
//
// Delta tracking against the majorant u_sigma_max; at a real collision the
// emission, then (lit scenes) next-event estimation with ratio-tracked shadow
// rays, then Russian roulette on the mean albedo and a Henyey-Greenstein
// direction. The background is seen by camera rays only. Random numbers: the
// PCG hash chain, seeded per pixel. Statistically, not bitwise, the CPU's twin.
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
uniform int u_spp;
uniform int u_max_bounces;
uniform float u_sigma_max;
uint rng_key, rng_counter;
float g_sigma_seen = 0.0;  // the largest sigma_t met at a tentative collision (Python refuses > u_sigma_max)

// Counter-based: the n-th number of a pixel is pcg(pcg(n) ^ key). (A plain 32-bit
// PCG stream per pixel drifted low after ~2^16 draws in a pixel, measurably.)
float rnd() {
    uint w = pcg_hash(pcg_hash(rng_counter++) ^ rng_key);
    return float(w >> 8u) * (1.0 / 16777216.0);
}

void field_at(vec3 p, out float value, out float sigma_t, out vec3 Le) {
    classify((p - u_origin) * u_inv_spacing, value, sigma_t, Le);
}

bool free_flight(vec3 o, vec3 d, float t_enter, float t_exit, out float t, out float value, out vec3 Le) {
    t = t_enter;
    value = 0.0;
    Le = vec3(0.0);
    for (int i = 0; i < 100000; ++i) {
        t -= log(1.0 - rnd()) / u_sigma_max;
        if (t >= t_exit) return false;
        float sigma_t;
        field_at(o + t * d, value, sigma_t, Le);
        g_sigma_seen = max(g_sigma_seen, sigma_t);
        if (rnd() < sigma_t / u_sigma_max) return true;
    }
    return false;
}

#ifdef VOLKIT_LIGHTS
float ratio_tracking(vec3 o, vec3 d, float t_enter, float t_exit) {
    float t = t_enter, T = 1.0;
    for (int i = 0; i < 100000; ++i) {
        t -= log(1.0 - rnd()) / u_sigma_max;
        if (t >= t_exit) break;
        float value, sigma_t;
        vec3 Le;
        field_at(o + t * d, value, sigma_t, Le);
        g_sigma_seen = max(g_sigma_seen, sigma_t);
        T *= 1.0 - sigma_t / u_sigma_max;
    }
    return T;
}

vec3 sample_hg(vec3 d) {
    float g = u_phase_g, xi = rnd(), c;
    if (abs(g) < 1e-6) {
        c = 1.0 - 2.0 * xi;
    } else {
        float sq = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi);
        c = (1.0 + g * g - sq * sq) / (2.0 * g);
    }
    c = clamp(c, -1.0, 1.0);
    float sn = sqrt(max(0.0, 1.0 - c * c)), phi = 6.283185307179586 * rnd();
    float sgn = d.z >= 0.0 ? 1.0 : -1.0;  // orthonormal frame of Duff et al. 2017
    float a = -1.0 / (sgn + d.z), b = d.x * d.y * a;
    vec3 u = vec3(1.0 + sgn * d.x * d.x * a, sgn * b, -sgn * d.x);
    vec3 v = vec3(b, sgn + d.y * d.y * a, -d.y);
    return sn * cos(phi) * u + sn * sin(phi) * v + c * d;
}
#endif

void path_trace(vec3 o0, vec3 d0, out vec3 mean, out vec3 second) {
    vec3 acc = vec3(0.0), acc2 = vec3(0.0);
    for (int s = 0; s < u_spp; ++s) {
        vec3 o = o0, d = d0, L = vec3(0.0), beta = vec3(1.0);
        for (int bounce = 0; bounce < u_max_bounces; ++bounce) {
            float te, tx, t, value;
            vec3 Le;
            intersect_box(o, d, te, tx);
            bool hit = tx > te && free_flight(o, d, te, tx, t, value, Le);
            if (!hit) {
                if (bounce == 0) L += beta * u_background;  // the backdrop, seen directly
                break;
            }
            vec3 x = o + t * d;
            L += beta * Le;
#ifdef VOLKIT_LIGHTS
            vec3 a = albedo_at(value);
            vec3 direct = u_ambient;
            for (int i = 0; i < u_n_lights; ++i) {
                vec3 w, E;
                float dist;
                light_incident(i, x, w, dist, E);
                float t0, t1;
                intersect_box(x, w, t0, t1);
                direct += phase_hg(dot(w, d)) * ratio_tracking(x, w, t0, min(t1, dist)) * E;
            }
            L += beta * a * direct;
            if (bounce + 1 == u_max_bounces) break;
            float q = (a.r + a.g + a.b) / 3.0;  // Russian roulette on the mean albedo
            if (!(rnd() < q)) break;
            beta *= a / q;
            o = x;
            d = sample_hg(d);
#else
            break;
#endif
        }
        acc += L;
        acc2 += L * L;
    }
    mean = acc / float(u_spp);
    second = acc2 / float(u_spp);
}

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    rng_key = pcg_hash(uint(py * u_size.x + px) + pcg_hash(u_seed));
    rng_counter = 0u;
    vec3 mean, second;
    path_trace(o, d, mean, second);
    radiance = vec4(mean, 1.0);
    diag = vec4(second, g_sigma_seen);  // the second moments (standard error), the largest sigma_t met
}
