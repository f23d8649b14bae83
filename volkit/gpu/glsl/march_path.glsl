// march_path.glsl: volumetric path tracing (delta tracking, next-event estimation).
//
// CPU twin: volkit.montecarlo.path_trace.
//
// Delta tracking against local majorants (one per brick of u_majorant, a
// MajorantGrid of volkit.montecarlo.majorant_grid; the global majorant is a grid
// of one brick); at a real collision the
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
// Local majorants (Novak et al. 2014, 2018; pbrt-v4's DDAMajorantIterator): a 3-D DDA
// (Amanatides and Woo 1987) walks the bricks a ray crosses; in each, tentative
// collisions come at the brick's own rate, and a sample that passes the brick's
// far face restarts there in the next brick (the exponential is memoryless), so a
// thin brick costs few null collisions and an empty one none. CPU twin of the
// walk: volkit.montecarlo._brick_segments.
//
// Shadow rays: ratio tracking against the majorants, or (u_residual = 1) residual ratio
// tracking (Novak, Selle, Jarosz 2014; CPU twin
// volkit.montecarlo.residual_ratio_tracking_transmittance): per brick a control sigma_c
// and a residual majorant sigma_r (u_control, volkit.montecarlo.gpu_tracking_residuals);
// T = exp(-sum sigma_c len) prod (1 - (sigma_t - sigma_c) / sigma_r), tentative
// collisions at rate sigma_r. Ratio tracking is the same loop with sigma_c = 0.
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
uniform sampler3D u_majorant; // one texel per brick: its majorant (texelFetch, brick (i, j, k) at texel (i, j, k))
uniform ivec3 u_maj_bricks;    // bricks per axis
uniform vec3 u_maj_scale;      // world -> brick coordinates: (p - u_origin) * u_maj_scale
uniform int u_iter_budget;  // loop iterations this pixel may take in this pass
uniform isampler2D u_first; // per pixel (row 0 at the top): the first sample index of this pass
uniform int u_residual;     // 1: shadow rays by residual ratio tracking (u_control), 0: ratio tracking
uniform sampler3D u_control; // per brick texel (control sigma_c, residual majorant sigma_r), when u_residual
uvec4 rng_state;            // (pixel, sample, seed, counter)
float g_ratio_seen = 0.0;   // the largest sigma_t / majorant met at a tentative collision (Python refuses > 1)
float g_residual_seen = 0.0; // the largest |sigma_t - sigma_c| / sigma_r met by residual tracking (refused > 1)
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

// A ray's walk through the majorant bricks: where it is (t), the brick it is in and its majorant.
struct Walk {
    float t, t_exit;  // the current distance and the end of the segment
    float sigma;      // the majorant of the current brick (residual walks: its residual majorant sigma_r)
    float control;    // residual walks: the current brick's control sigma_c (0 otherwise)
    float tau_c;      // residual walks: the control's optical depth over the bricks left so far
    float t_brick;    // where the ray entered the current brick
    bool residual;    // a residual walk (u_control) or a majorant walk (u_majorant)
    float t_end;      // where the ray leaves the current brick (or the segment)
    ivec3 b, step;    // the current brick, the brick step per axis
    vec3 t_next, t_delta;  // the distance to the next face per axis, and between faces
};

void walk_brick(inout Walk w) {
    if (w.residual) {
        vec2 cr = texelFetch(u_control, w.b, 0).rg;
        w.control = cr.r;
        w.sigma = cr.g;
    } else {
        w.sigma = texelFetch(u_majorant, w.b, 0).r;
    }
    w.t_end = min(min(min(w.t_next.x, w.t_next.y), w.t_next.z), w.t_exit);
}

Walk walk_begin(vec3 o, vec3 d, float t_enter, float t_exit, bool residual) {
    Walk w;
    w.t = t_enter;
    w.t_exit = t_exit;
    w.residual = residual;
    w.control = 0.0;
    w.tau_c = 0.0;
    w.t_brick = t_enter;
    vec3 q = (o + t_enter * d - u_origin) * u_maj_scale, dq = d * u_maj_scale;
    for (int a = 0; a < 3; ++a) {  // the brick the ray moves into from t_enter (a start on a face: the one ahead)
        float c = dq[a] < 0.0 ? ceil(q[a]) - 1.0 : floor(q[a]);
        w.b[a] = clamp(int(c), 0, u_maj_bricks[a] - 1);
        w.step[a] = dq[a] > 0.0 ? 1 : -1;
        w.t_delta[a] = dq[a] != 0.0 ? 1.0 / abs(dq[a]) : 3.0e38;
        w.t_next[a] = dq[a] != 0.0 ? t_enter + (float(w.b[a] + (dq[a] > 0.0 ? 1 : 0)) - q[a]) / dq[a] : 3.0e38;
    }
    walk_brick(w);
    return w;
}

// Into the next brick; false once the ray has left the segment.
bool walk_next(inout Walk w) {
    w.tau_c += w.control * (w.t_end - w.t_brick);  // the brick just left (the last one too)
    if (w.t_end >= w.t_exit) return false;
    w.t = w.t_end;
    w.t_brick = w.t_end;
    int a = w.t_next.x <= w.t_next.y ? (w.t_next.x <= w.t_next.z ? 0 : 2) : (w.t_next.y <= w.t_next.z ? 1 : 2);
    w.b[a] += w.step[a];
    w.t_next[a] += w.t_delta[a];
    if (w.b[a] < 0 || w.b[a] >= u_maj_bricks[a]) {  // rounding at the far face: stay in the last brick
        w.b[a] -= w.step[a];
        w.t_next[a] = 3.0e38;
    }
    walk_brick(w);
    return true;
}

// The next tentative collision (at w.t, majorant w.sigma); false once the ray has left the segment
// (or the budget ran out: g_cut).
bool tentative(inout Walk w) {
    for (int i = 0; i < 1000000000; ++i) {
        if (!tick()) return false;
        if (w.sigma > 0.0) {
            float dt = -log(1.0 - rnd()) / w.sigma;
            if (w.t + dt < w.t_end) {
                w.t += dt;
                return true;
            }
        }
        if (!walk_next(w)) return false;
    }
    g_cut = true;  // ended by the driver, not by the medium
    return false;
}

bool free_flight(vec3 o, vec3 d, float t_enter, float t_exit, out float t, out float value, out vec3 Le) {
    t = t_enter;
    value = 0.0;
    Le = vec3(0.0);
    Walk w = walk_begin(o, d, t_enter, t_exit, false);
    for (int i = 0; i < 1000000000; ++i) {
        if (!tentative(w)) return false;
        float sigma_t;
        field_at(o + w.t * d, value, sigma_t, Le);
        g_ratio_seen = max(g_ratio_seen, sigma_t / w.sigma);
        if (rnd() * w.sigma < sigma_t) {
            t = w.t;
            return true;
        }
    }
    g_cut = true;  // ended by the driver, not by the medium
    return false;
}

#if defined(VOLKIT_LIGHTS) || defined(VOLKIT_SURFACES)
// The shadow ray's transmittance: ratio tracking, or residual ratio tracking when u_residual.
float ratio_tracking(vec3 o, vec3 d, float t_enter, float t_exit) {
    float T = 1.0;
    if (!(t_exit > t_enter)) return T;
    Walk w = walk_begin(o, d, t_enter, t_exit, u_residual != 0);
    for (int i = 0; i < 1000000000; ++i) {
        if (!tentative(w)) return g_cut ? 0.0 : T * exp(-w.tau_c);
        float value, sigma_t;
        vec3 Le;
        field_at(o + w.t * d, value, sigma_t, Le);
        float r = (sigma_t - w.control) / w.sigma;  // ratio tracking: control 0, sigma the majorant
        if (w.residual) g_residual_seen = max(g_residual_seen, abs(r));
        else g_ratio_seen = max(g_ratio_seen, r);
        T *= 1.0 - r;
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
    // the sums of L^2 (standard error), the largest sigma_t / majorant met; minus the largest residual
    // ratio where it exceeds 1 (volkit.montecarlo.check_residual_ratio refuses it by name)
    diag = vec4(sum2, g_residual_seen > 1.0 + 1e-5 ? -g_residual_seen : g_ratio_seen);
}
