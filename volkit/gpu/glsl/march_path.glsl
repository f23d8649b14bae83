// march_path.glsl: volumetric path tracing (delta tracking, next-event estimation).
//
// CPU twin: volkit.montecarlo.path_trace.
//
// Delta tracking against the majorant u_sigma_max; at a real collision the
// emission, then (lit scenes) next-event estimation with ratio-tracked shadow
// rays, then Russian roulette on the throughput's largest channel and a Henyey-Greenstein
// direction. The background is seen by camera rays only. Statistically, not
// bitwise, the CPU's twin. With surfaces (VOLKIT_SURFACES, surfaces.glsl) a path's
// medium ends at the first surface, which scores its direct light (ratio-tracked
// shadow rays, visibility) and bounces in a cosine-distributed direction.
//
// Random numbers: sample s of pixel p draws its n-th number from the bijective
// hash pcg4d(p, s, seed, n), so a sample's path depends on (seed, pixel, sample
// index) only: not on the pass that computes it, and no two samples, pixels or
// seeds share a stream.
//
// Passes: llvmpipe ends every loop of a fragment once all its loops together
// have iterated 65535 times (one counter per shader, measured), silently. So each
// loop iteration here counts against u_iter_budget (below that cap on llvmpipe,
// unlimited elsewhere); when it is spent, the sample in flight is dropped and the
// pixel reports how many samples it completed. Python runs the pixels that are
// not done again from their next sample index (u_first), a pass at a time.
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
uniform int u_spp;          // samples per pixel in all: indices u_first .. u_spp - 1 are left
uniform int u_max_bounces;
uniform float u_sigma_max;
uniform int u_iter_budget;  // loop iterations this pixel may take in this pass
uniform isampler2D u_first; // per pixel (row 0 at the top): the first sample index of this pass
uvec4 rng_state;            // (pixel, sample, seed, counter)
float g_sigma_seen = 0.0;   // the largest sigma_t met at a tentative collision (Python refuses > u_sigma_max)
int g_iters = 0;            // loop iterations so far in this pixel
bool g_cut = false;         // the budget ran out (or a loop ended without finishing): drop the sample in flight

// pcg4d of M. Jarzynski, M. Olano, "Hash Functions for GPU Rendering", JCGT 9(3), 2020:
// each step is invertible, so distinct inputs give distinct outputs.
uvec4 pcg4d(uvec4 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.w; v.y += v.z * v.x; v.z += v.x * v.y; v.w += v.y * v.z;
    v ^= v >> 16u;
    v.x += v.y * v.w; v.y += v.z * v.x; v.z += v.x * v.y; v.w += v.y * v.z;
    return v;
}

float rnd() {
    uint w = pcg4d(rng_state).x;
    rng_state.w += 1u;
    return float(w >> 8u) * (1.0 / 16777216.0);
}

// Count one loop iteration; false once the pass's budget is spent.
bool tick() {
    g_iters += 1;
    if (g_iters > u_iter_budget) g_cut = true;
    return !g_cut;
}

// Count the n iterations of a loop that does not tick itself (the surfaces' hit loops).
bool charge(int n) {
    g_iters += n;
    if (g_iters > u_iter_budget) g_cut = true;
    return !g_cut;
}

void field_at(vec3 p, out float value, out float sigma_t, out vec3 Le) {
    classify((p - u_origin) * u_inv_spacing, value, sigma_t, Le);
}

bool free_flight(vec3 o, vec3 d, float t_enter, float t_exit, out float t, out float value, out vec3 Le) {
    t = t_enter;
    value = 0.0;
    Le = vec3(0.0);
    for (int i = 0; i < 1000000000; ++i) {
        if (!tick()) return false;
        t -= log(1.0 - rnd()) / u_sigma_max;
        if (t >= t_exit) return false;
        float sigma_t;
        field_at(o + t * d, value, sigma_t, Le);
        g_sigma_seen = max(g_sigma_seen, sigma_t);
        if (rnd() < sigma_t / u_sigma_max) return true;
    }
    g_cut = true;  // ended by the driver, not by the medium
    return false;
}

#if defined(VOLKIT_LIGHTS) || defined(VOLKIT_SURFACES)
float ratio_tracking(vec3 o, vec3 d, float t_enter, float t_exit) {
    float t = t_enter, T = 1.0;
    for (int i = 0; i < 1000000000; ++i) {
        if (!tick()) return 0.0;
        t -= log(1.0 - rnd()) / u_sigma_max;
        if (t >= t_exit) return T;
        float value, sigma_t;
        vec3 Le;
        field_at(o + t * d, value, sigma_t, Le);
        g_sigma_seen = max(g_sigma_seen, sigma_t);
        T *= 1.0 - sigma_t / u_sigma_max;
    }
    g_cut = true;  // ended by the driver, not by the medium
    return 0.0;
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

#ifdef VOLKIT_SURFACES
// The ratio-tracked shadow ray from x towards a light, through the (clipped) medium.
float shadow_ratio(vec3 x, vec3 w, float dist) {
    float t0, t1;
    intersect_box(x, w, t0, t1);
#ifdef VOLKIT_CLIP
    clip_interval(x, w, t0, t1);
#endif
    return ratio_tracking(x, w, t0, min(t1, dist));
}

// The surface's direct light at x (normal n facing wo): volkit.surface.shade with ratio-tracked shadow rays.
vec3 surface_direct(int i, vec3 x, vec3 n, vec3 wo) {
    vec3 L = u_surf_albedo[i] * u_ambient;
    for (int k = 0; k < u_n_lights; ++k) {
        if (!tick()) break;
        vec3 w, E;
        float dist;
        light_incident(k, x, w, dist, E);
        float c = dot(n, w);
        if (!(c > 0.0 && max(max(E.r, E.g), E.b) > 0.0)) continue;
        if (!charge(u_surf_iters)) break;
        if (surface_visibility(x + SURFACE_EPS * n, w, dist) == 0.0) continue;
        L += surface_brdf(i, n, w, wo) * E * (c * shadow_ratio(x, w, dist));
    }
    return L;
}

// A cosine-distributed direction about n (Malley's method; CPU twin volkit.montecarlo.sample_cosine).
vec3 sample_cosine(vec3 n) {
    float xi1 = rnd(), xi2 = rnd();
    float r = sqrt(xi1), phi = 6.283185307179586 * xi2;
    float sgn = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sgn + n.z), b = n.x * n.y * a;
    vec3 u = vec3(1.0 + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
    vec3 v = vec3(b, sgn + n.y * n.y * a, -n.y);
    return r * cos(phi) * u + r * sin(phi) * v + sqrt(1.0 - xi1) * n;
}
#endif

// Samples first .. u_spp - 1 of pixel `pixel` until the budget runs out: their sums of L
// and L^2, and how many completed (the one in flight when the budget ran out is dropped).
int path_trace(vec3 o0, vec3 d0, uint pixel, int first, out vec3 sum, out vec3 sum2) {
    sum = vec3(0.0);
    sum2 = vec3(0.0);
    int done = 0;
    for (int s = first; s < u_spp; ++s) {
        if (!tick()) break;
        rng_state = uvec4(pixel, uint(s), u_seed, 0u);
        vec3 o = o0, d = d0, L = vec3(0.0), beta = vec3(1.0);
        bool finished = false;
        for (int bounce = 0; bounce < u_max_bounces; ++bounce) {
            if (!tick()) break;
            float te, tx, t, value;
            vec3 Le;
            intersect_box(o, d, te, tx);
#ifdef VOLKIT_CLIP
            clip_interval(o, d, te, tx);  // the cut-away: the removed medium neither scatters nor shadows
#endif
#ifdef VOLKIT_SURFACES
            // the medium ends at the first surface (volkit.montecarlo.path_trace with Scene.surfaces)
            int si;
            vec3 sn;
            if (!charge(u_surf_iters)) break;
            float ts = surfaces_first_hit(o, d, si, sn);
            if (si >= 0) tx = max(min(tx, ts), te);
#endif
            bool hit = tx > te && free_flight(o, d, te, tx, t, value, Le);
            if (g_cut) break;
#ifdef VOLKIT_SURFACES
            if (!hit && si >= 0) {  // the surface: its direct light, then a diffuse bounce
                vec3 x = o + ts * d, wo = -d;
                vec3 n = dot(sn, wo) < 0.0 ? -sn : sn;
                L += beta * surface_direct(si, x, n, wo);
                if (g_cut) break;
                finished = true;
                if (bounce + 1 == u_max_bounces) break;
                vec3 wi = sample_cosine(n);
                vec3 scattered = beta * 3.141592653589793 * surface_brdf(si, n, wi, wo);
                float q = min(max(scattered.r, max(scattered.g, scattered.b)), 1.0);
                if (!(rnd() < q)) break;
                finished = false;
                beta = scattered / q;
                o = x;
                d = wi;
                continue;
            }
#endif
            if (!hit) {
                if (bounce == 0) L += beta * u_background;  // the backdrop, seen directly
                finished = true;
                break;
            }
            vec3 x = o + t * d;
            L += beta * Le;
#ifdef VOLKIT_LIGHTS
            vec3 a = albedo_at(value);
            vec3 direct = u_ambient;
            for (int i = 0; i < u_n_lights; ++i) {
                if (!tick()) break;
                vec3 w, E;
                float dist;
                light_incident(i, x, w, dist, E);
                float t0, t1;
                intersect_box(x, w, t0, t1);
#ifdef VOLKIT_CLIP
                clip_interval(x, w, t0, t1);
#endif
#ifdef VOLKIT_SURFACES
                if (!charge(u_surf_iters)) break;
                if (surface_visibility(x, w, dist) == 0.0) continue;  // slide 38's V
#endif
                direct += phase_hg(dot(w, d)) * ratio_tracking(x, w, t0, min(t1, dist)) * E;
            }
            if (g_cut) break;
            L += beta * a * direct;
            finished = true;
            if (bounce + 1 == u_max_bounces) break;
            // Russian roulette on the largest channel of the throughput after this collision (pbrt's
            // rule): every channel's weight stays <= 1, so its variance is finite at any albedo
            vec3 scattered = beta * a;
            float q = min(max(scattered.r, max(scattered.g, scattered.b)), 1.0);
            if (!(rnd() < q)) break;
            finished = false;
            beta = scattered / q;
            o = x;
            d = sample_hg(d);
#else
            finished = true;
            break;
#endif
        }
        if (!finished) g_cut = true;  // the budget (or the driver) ended the path early
        if (g_cut) break;
        sum += L;
        sum2 += L * L;
        done += 1;
    }
    return done;
}

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    vec3 sum, sum2;
    int done = path_trace(o, d, uint(py * u_size.x + px), texelFetch(u_first, ivec2(px, py), 0).r, sum, sum2);
    radiance = vec4(sum, float(done));
    diag = vec4(sum2, g_sigma_seen);  // the sums of L^2 (standard error), the largest sigma_t met
}
