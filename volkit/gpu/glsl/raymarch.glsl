// raymarch.glsl: the volkit ray-marching fragment shader, a template with slots.
//
// One fragment = one pixel = one ray; the CPU twin is volkit.render with
// volkit.march.front_to_back (and its variants). Each line "//@slot NAME"
// below is replaced by a snippet, one small .glsl file per stage, picked
// by name from Python or replaced with your own through
// volkit.gpu.render(..., slots={"NAME": source}). Every snippet documents
// its contract in its header; you can fill one slot without reading the
// rest of this file. Slots, in the order they are pasted:
//
//   jitter       float jitter_offset(uint pixel_index, uint seed)     jitter_pcg.glsl
//   reconstruct  vec4  reconstruct(sampler3D tex, vec3 g)              reconstruct_*.glsl
//                (optionally float reconstruct_volume(vec3 g), see reconstruct_trilinear.glsl)
//   transfer     vec4  transfer(float value)                           transfer_*.glsl
//   classify     void  classify(vec3 g, out float value, out float sigma_t, out vec3 Lv)
//                                                                      classify_post/pre.glsl
//   composite    void  composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt)
//                                                                      composite_front_to_back.glsl
//   terminate    bool  terminate(float T)                              terminate_threshold.glsl
//
// The loop of main() is the pseudo-code of slide 36 with the sample
// positions of volkit.march: interval edges e_0 = t_enter,
// e_k = min(t_enter + (k - u) * step, t_exit), n = ceil(len / step + u)
// intervals, one sample at each interval's midpoint. For the midpoint rule,
// march_interior() takes all intervals but the last first, the same samples
// with less bookkeeping (see there); the loop then takes the last one.
//
// Python prepends "#version ...", the VOLKIT_MARCH define (0 midpoint,
// 1 left Riemann, 2 trapezoid, 3 closed form, 4 ray-cast isosurface, 5 path tracing,
// 6 adaptive steps, 7 stored per-brick steps), VOLKIT_SKIP_EMPTY when
// empty-space skipping is on (shipped stages, midpoint rule) and
// VOLKIT_LIGHTS for lit scenes (single scattering with shadow rays).

#define MARCH_MIDPOINT 0
#define MARCH_LEFT 1
#define MARCH_TRAPEZOID 2
#define MARCH_CLOSED_FORM 3
#define MARCH_ISOSURFACE 4
#define MARCH_PATH 5
#define MARCH_ADAPTIVE 6
#define MARCH_STORED 7

uniform sampler3D u_volume;      // the scalar volume, texel (i, j, k) = node (i, j, k)
uniform sampler3D u_volume_quad; // texel (i, j, k) = nodes (i|i+1, j|j+1, k) as (x, y, z, w), see reconstruct_trilinear.glsl
uniform sampler3D u_classified;  // pre-classified (sigma_t, r, g, b) per node (classify = "pre")
uniform sampler2D u_transfer;    // transfer.table(n) as an n x 1 texture: (sigma_t, r, g, b)
uniform ivec3 u_shape;           // nodes along x, y, z
uniform vec3 u_origin;           // world position of node (0, 0, 0)
uniform vec3 u_inv_spacing;      // 1 / spacing: g = (p - origin) * inv_spacing
uniform vec3 u_lower, u_upper;   // world bounds of the volume
uniform float u_value_offset;    // data value = offset + scale * texel (texel in [0, 1] for
uniform float u_value_scale;     //   8/16-bit normalised textures; offset 0, scale 1 for float32)
uniform vec2 u_domain;           // transfer-function domain (lo, hi)
uniform int u_table_size;        // n texels in u_transfer
uniform float u_table_scale;     // (n - 1) / (hi - lo): value -> texel coordinate, no division per sample
uniform vec3 u_inv_shape;        // 1 / u_shape (texture coordinate of node i: (i + 0.5) * u_inv_shape)
uniform vec3 u_eye, u_forward, u_right, u_up;  // the Camera's frame (true_up)
uniform vec2 u_half;             // (half width, half height) of the image plane (Camera.half_extent)
uniform int u_ortho;             // 1: orthographic, 0: perspective
uniform ivec2 u_size;            // image width, height
uniform float u_step;            // sample distance (world units)
uniform float u_threshold;       // early termination: stop when T < threshold (0 = off)
uniform vec3 u_background;       // radiance behind the volume
uniform int u_use_jitter;        // 1 when the render has a seed
uniform uint u_seed;

layout(location = 0) out vec4 out_radiance;  // (L.r, L.g, L.b, T)
layout(location = 1) out vec4 out_diag;      // (samples taken, depth, terminated, samples evaluated)

// Points this close outside the node-centred bounds (in voxels) count as
// inside: the float32 twin of the CPU's 1e-9, it absorbs the rounding of
// o + t * d at the ray's entry and exit.
const float INSIDE_EPS = 1e-4;

// True while main() marches the interior intervals 1 .. n-2 (see march_interior): their
// midpoints lie on the chord at least half a step from both of its ends, so inside the
// box up to float32 rounding, which INSIDE_EPS absorbs anyway. The test is then skipped.
bool g_interior = false;

bool inside_grid(vec3 g) {
    if (g_interior) return true;
    return all(greaterThanEqual(g, vec3(-INSIDE_EPS))) && all(lessThanEqual(g, vec3(u_shape - 1) + INSIDE_EPS));
}

//@slot jitter

//@slot reconstruct

#ifndef VOLKIT_RECONSTRUCT_VOLUME
float reconstruct_volume(vec3 g) { return reconstruct(u_volume, g).r; }
#endif

//@slot transfer

//@slot classify

//@slot composite

//@slot terminate

#ifdef VOLKIT_SNAP_NEAREST
// ---- exact sample positions for discontinuous filters (nearest) --------
// A float32 g within SNAP_BAND voxels of a cell boundary (or a face) is
// re-derived in double precision with the very operations numpy performs
// (camera ray, slab intersection, interval edges, o + t d, (p - origin) /
// spacing), so the voxel chosen is the CPU's. float32 g is off by at most
// a few 1e-5 voxels for grids up to 2048, far inside the band.
const float SNAP_BAND = 1e-3;
uniform dvec3 u_eye_d, u_forward_d, u_right_d, u_up_d, u_lower_d, u_upper_d, u_origin_d, u_spacing_d;
uniform dvec2 u_half_d;
uniform double u_step_d;
dvec3 od, dd;
double ted, txd, ud;
int nd;

void setup_exact(int px, int py, float uj) {
    precise double u = 2.0LF * (double(px) + 0.5LF) / double(u_size.x) - 1.0LF;
    precise double v = 1.0LF - 2.0LF * (double(py) + 0.5LF) / double(u_size.y);
    precise dvec3 off = (u * u_half_d.x) * u_right_d + (v * u_half_d.y) * u_up_d;
    if (u_ortho == 0) {
        precise dvec3 dir = u_forward_d + off;
        precise double len = sqrt((dir.x * dir.x + dir.y * dir.y) + dir.z * dir.z);
        dd = dir / len;
        od = u_eye_d;
    } else {
        od = u_eye_d + off;
        dd = u_forward_d;
    }
    precise double near = -1.0e300LF, far = 1.0e300LF;
    for (int a = 0; a < 3; ++a) {
        if (dd[a] == 0.0LF) {
            if (od[a] < u_lower_d[a] || od[a] > u_upper_d[a]) { near = 1.0e300LF; far = -1.0e300LF; }
        } else {
            precise double t0 = (u_lower_d[a] - od[a]) / dd[a];
            precise double t1 = (u_upper_d[a] - od[a]) / dd[a];
            near = max(near, min(t0, t1));
            far = min(far, max(t0, t1));
        }
    }
    ted = max(near, 0.0LF);
    txd = far;
    ud = double(uj);  // a 24-bit value: exact in float and double
    precise double chord = txd - ted;
    nd = chord > 0.0LF ? max(int(ceil(chord / u_step_d + ud - 1e-9LF)), 1) : 0;
}

// which: 0 the midpoint of interval k, 1 its start, 2 its end.
vec3 snap_nearest(vec3 g, int k, int which) {
    vec3 f = fract(g + 0.5);
    bool near_cell = any(lessThan(min(f, 1.0 - f), vec3(SNAP_BAND)));
    bool near_face = any(lessThan(g, vec3(SNAP_BAND))) || any(greaterThan(g, vec3(u_shape - 1) - SNAP_BAND));
    if (!(near_cell || near_face)) return g;
    precise double fk = double(k);
    precise double s = min(ted + max(fk - ud, 0.0LF) * u_step_d, txd);
    precise double e = (k + 1 == nd) ? txd : min(ted + (fk + 1.0LF - ud) * u_step_d, txd);
#if VOLKIT_MARCH == MARCH_CLOSED_FORM
    s = ted;
    e = txd;
#endif
    precise double t = which == 0 ? s + 0.5LF * (e - s) : (which == 1 ? s : e);
    precise dvec3 gd = (od + t * dd - u_origin_d) / u_spacing_d;
    dvec3 hi = dvec3(u_shape - 1);
    if (any(lessThan(gd, dvec3(-1e-9LF))) || any(greaterThan(gd, hi + 1e-9LF))) return vec3(-1.0e4);
    dvec3 gc = clamp(gd, dvec3(0.0LF), hi);
    return vec3(min(ivec3(floor(gc + 0.5LF)), u_shape - 1));  // the CPU's node, as an exact float
}
#endif

// The classified volume at grid point g, the k-th interval's point "which".
void sample_at(vec3 g, int k, int which, out float sigma_t, out vec3 Lv) {
#ifdef VOLKIT_SNAP_NEAREST
    g = snap_nearest(g, k, which);
#endif
    float value;
    classify(g, value, sigma_t, Lv);
}

#ifdef VOLKIT_SKIP_EMPTY
// ---- empty-space skipping (exact) ---------------------------------------
// u_occupancy has one texel per brick of u_brick^3 cells: 0 where every
// voxel the filter can touch from inside the brick (the brick plus a
// one-voxel apron) classifies to sigma_t = 0. A sample there adds
// T (1 - exp(0)) Lv = 0 and leaves T alone, so jumping over such samples
// changes nothing but the work: they still count as samples taken.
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

#if VOLKIT_MARCH == MARCH_MIDPOINT && !defined(VOLKIT_LIGHTS)
// ---- all intervals but the last, fast and exact -----------------------------
// When n > 2, interval 0 is [0, (1 - u) step] and intervals k = 1 .. n-2 are
// [(k - u) step, (k + 1 - u) step]: none is clamped to the chord or is the last
// one, so they need none of the general loop's min/max/last-interval bookkeeping.
// Their midpoints lie on the chord, inside the box up to float32 rounding (which
// INSIDE_EPS absorbs anyway), so the reconstruct slot's inside test is skipped
// (g_interior). Samples go four per iteration with the termination test after
// each four; a group that crosses the threshold is rolled back and redone one
// sample at a time, so the ray stops at the very sample the per-sample loop would.
// With empty-space skipping the occupancy under a group's first sample is read
// once per group (a sample in an empty brick adds exactly 0, so a group may
// straddle bricks). Marches k = 0 .. n-2 and returns the next k for the general
// loop (n - 1), or, with stopped = true, the interval after the one that stopped
// the ray. taken/evaluated count as in main().
int march_interior(int n, float uj, vec3 g_enter, vec3 dg, inout vec3 L, inout float T,
                   inout int taken, inout int evaluated, out bool stopped) {
    float sigma_t;
    vec3 Lv;
    g_interior = true;
    stopped = false;
    float e0 = (1.0 - uj) * u_step;
    sample_at(g_enter + (0.5 * e0) * dg, 0, 0, sigma_t, Lv);
    composite(L, T, sigma_t, Lv, e0);
    int k = 1;
    int skipped = 0;
    if (terminate(T)) {
        stopped = true;
    } else {
        vec3 dgs = u_step * dg;
        float half_u = 0.5 - uj;
        int last = n - 1;  // the interval the general loop takes
        while (k + 4 <= last) {
#ifdef VOLKIT_SKIP_EMPTY
            int next = skip_empty(g_enter + (float(k) + half_u) * dgs, g_enter, dg, k, last, uj);
            if (next > k) {
                skipped += next - k;
                k = next;
                continue;
            }
#endif
            vec3 L0 = L;
            float T0 = T;
            sample_at(g_enter + (float(k) + half_u) * dgs, k, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            sample_at(g_enter + (float(k + 1) + half_u) * dgs, k + 1, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            sample_at(g_enter + (float(k + 2) + half_u) * dgs, k + 2, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            sample_at(g_enter + (float(k + 3) + half_u) * dgs, k + 3, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            if (terminate(T)) {  // somewhere in these four: redo them one by one
                L = L0;
                T = T0;
                break;
            }
            k += 4;
        }
        for (; k < last; ++k) {
            sample_at(g_enter + (float(k) + half_u) * dgs, k, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            if (terminate(T)) {
                stopped = true;
                k += 1;
                break;
            }
        }
    }
    g_interior = false;
    taken += k;
    evaluated += k - skipped;
    return k;
}
#endif

// Slab-method ray/box intersection (volkit.march.intersect_box): t_enter
// clamped to 0, a zero direction component constrains nothing inside its slab.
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

#ifdef VOLKIT_LIGHTS
// ---- single scattering: the twin of volkit.light.lit_field ---------------
// Lv(x, w) = Le + albedo * (ambient + sum_lights phase(cos) E T_shadow), only
// where albedo and sigma_t are > 0. Shadow rays march from the sample to the
// box exit (or the light) with the camera rays' midpoint scheme and the same
// early termination; a homogeneous volume uses the closed form.
#define MAX_LIGHTS 4
uniform int u_n_lights;
uniform int u_light_kind[MAX_LIGHTS];  // 0 point light, 1 directional light
uniform vec3 u_light_vec[MAX_LIGHTS];  // point: position; directional: unit direction of travel
uniform vec3 u_light_rgb[MAX_LIGHTS];  // point: intensity I (E = I / d^2); directional: irradiance E
uniform vec3 u_ambient;                // sum of the ambient lights
uniform float u_phase_g;               // Henyey-Greenstein mean cosine (0: isotropic)
uniform float u_shadow_step;
uniform int u_homogeneous;             // 1: Beer's law in closed form along shadow rays
uniform sampler2D u_albedo;            // albedo table, looked up like u_transfer
uniform vec3 u_spacing;

vec3 albedo_at(float value) {
    float f = clamp((value - u_domain.x) * u_table_scale, 0.0, float(u_table_size - 1));
    int j = min(int(floor(f)), u_table_size - 2);
    float w = f - float(j);
    return ((1.0 - w) * texelFetch(u_albedo, ivec2(j, 0), 0) + w * texelFetch(u_albedo, ivec2(j + 1, 0), 0)).rgb;
}

float phase_hg(float c) {
    float g = u_phase_g;
    return (1.0 - g * g) / (12.566370614359172 * pow(1.0 + g * g - 2.0 * g * c, 1.5));
}

float sigma_at(vec3 p) {
    float value, sigma_t;
    vec3 Lv;
    classify((p - u_origin) * u_inv_spacing, value, sigma_t, Lv);
    return sigma_t;
}

// One interval j of a shadow ray; true when early termination stops the ray.
bool shadow_interval(int j, int n, float len, vec3 p, vec3 w, float t0, inout float T) {
    float s = float(j) * u_shadow_step;
    float e = (j + 1 == n) ? len : min(s + u_shadow_step, len);
    float dt = e - s;
    T *= exp(-sigma_at(p + (t0 + s + 0.5 * dt) * w) * dt);
    return u_threshold > 0.0 && T < u_threshold;
}

float shadow_transmittance(vec3 p, vec3 w, float dist) {
    float t0, t1;
    intersect_box(p, w, t0, t1);
    t1 = min(t1, dist);
    float len = t1 - t0;
    if (!(len > 0.0)) return 1.0;
    if (u_homogeneous != 0) return exp(-sigma_at(p + (t0 + 0.5 * len) * w) * len);
    int n = max(int(ceil(len / u_shadow_step - 1e-9)), 1);
    float T = 1.0;
    // Four intervals per iteration: llvmpipe stops any loop after 65535 iterations per
    // pixel, counted over all its entries (all samples of the camera ray), so this
    // quadruples what one pixel can march (Python refuses renders that would still hit it).
    int j = 0;
    bool stop = false;
    for (; j + 4 <= n; j += 4) {
        if (shadow_interval(j, n, len, p, w, t0, T) || shadow_interval(j + 1, n, len, p, w, t0, T) ||
            shadow_interval(j + 2, n, len, p, w, t0, T) || shadow_interval(j + 3, n, len, p, w, t0, T)) {
            stop = true;
            break;
        }
    }
    for (; !stop && j < n; ++j)
        if (shadow_interval(j, n, len, p, w, t0, T)) break;
    return T;
}

// Light i seen from p: unit direction w towards it, distance, unshadowed radiance E
// (point: I / d^2; directional: its irradiance, at "infinite" distance).
void light_incident(int i, vec3 p, out vec3 w, out float dist, out vec3 E) {
    if (u_light_kind[i] == 0) {
        vec3 v = u_light_vec[i] - p;
        dist = max(length(v), 1e-12);
        w = v / dist;
        E = u_light_rgb[i] / (dist * dist);
    } else {
        w = -u_light_vec[i];
        dist = 3.0e38;
        E = u_light_rgb[i];
    }
}

vec3 lit_radiance(vec3 g, float value, float sigma_t, vec3 Lv, vec3 d) {
    vec3 a = albedo_at(value);
    if (!(max(max(a.r, a.g), a.b) > 0.0 && sigma_t > 0.0)) return Lv;
    vec3 p = u_origin + g * u_spacing;
    vec3 inscatter = u_ambient;
    for (int i = 0; i < u_n_lights; ++i) {
        vec3 w, E;
        float dist;
        light_incident(i, p, w, dist, E);
        inscatter += phase_hg(dot(w, d)) * shadow_transmittance(p, w, dist) * E;
    }
    return Lv + a * inscatter;
}
#endif

#if VOLKIT_MARCH == MARCH_ISOSURFACE
// ---- ray-cast isosurface: the twin of volkit.iso.raycast_isosurface ------
// Samples at t_enter + k step (the last at t_exit); the first pair on opposite
// sides of the level brackets the hit, refined by 40 bisections; shaded with
// the central-difference gradient of the reconstructed value (two-sided
// Lambert, headlight or a fixed light, plus ambient).
uniform float u_iso_level;
uniform vec3 u_iso_color;
uniform float u_iso_ambient;
uniform int u_iso_headlight;
uniform vec3 u_iso_light;   // unit direction the light travels (when not a headlight)
uniform float u_grad_step;  // world units

float iso_value(vec3 p) {
    float value, sigma_t;
    vec3 Lv;
    classify((p - u_origin) * u_inv_spacing, value, sigma_t, Lv);
    return value;
}

void isosurface(vec3 o, vec3 d, float t_enter, float t_exit, int n, out vec3 L, out float T, out float depth, out bool hit) {
    hit = false;
    float a = 0.0, b = 0.0;
    if (n > 0) {
        float prev = iso_value(o + t_enter * d) - u_iso_level;
        for (int k = 1; k <= n; ++k) {
            float t = min(t_enter + float(k) * u_step, t_exit);
            float cur = iso_value(o + t * d) - u_iso_level;
            if (sign(cur) != sign(prev) || cur == 0.0) {
                hit = true;
                a = min(t_enter + float(k - 1) * u_step, t_exit);
                b = t;
                break;
            }
            prev = cur;
        }
    }
    if (!hit) {
        L = u_background;
        T = 1.0;
        depth = t_exit;
        return;
    }
    float fa = iso_value(o + a * d) - u_iso_level;
    for (int i = 0; i < 40; ++i) {
        float m = 0.5 * (a + b);
        float fm = iso_value(o + m * d) - u_iso_level;
        if (sign(fm) == sign(fa)) { a = m; fa = fm; } else { b = m; }
    }
    depth = 0.5 * (a + b);
    vec3 p = o + depth * d;
    float h = u_grad_step;
    vec3 g = vec3(iso_value(p + vec3(h, 0, 0)) - iso_value(p - vec3(h, 0, 0)),
                  iso_value(p + vec3(0, h, 0)) - iso_value(p - vec3(0, h, 0)),
                  iso_value(p + vec3(0, 0, h)) - iso_value(p - vec3(0, 0, h))) / (2.0 * h);
    vec3 nrm = g / max(length(g), 1e-30);
    vec3 l = u_iso_headlight != 0 ? -d : -u_iso_light;
    float lambert = abs(dot(nrm, l));
    L = u_iso_color * (u_iso_ambient + (1.0 - u_iso_ambient) * lambert);
    T = 0.0;
}
#endif

#if VOLKIT_MARCH == MARCH_PATH
// ---- volumetric path tracing: the twin of volkit.montecarlo.path_trace ----
// Delta tracking against the majorant u_sigma_max; at a real collision the
// emission, then (lit scenes) next-event estimation with ratio-tracked shadow
// rays, then Russian roulette on the mean albedo and a Henyey-Greenstein
// direction. The background is seen by camera rays only. Random numbers: the
// PCG hash chain, seeded per pixel. Statistically, not bitwise, the CPU's twin.
uniform int u_spp;
uniform int u_max_bounces;
uniform float u_sigma_max;
uint rng_key, rng_counter;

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
#endif

#if VOLKIT_MARCH == MARCH_ADAPTIVE || VOLKIT_MARCH == MARCH_STORED
// The state of a ray before its first sample (depth: the chord's end unless it terminates).
void march_begin(float t_enter, float chord, out vec3 L, out float T, out int taken, out bool stopped, out float depth) {
    L = vec3(0.0);
    T = 1.0;
    taken = 0;
    stopped = false;
    depth = t_enter + max(chord, 0.0);
}

// One interval [s, e] (offsets from t_enter) with its midpoint sample; true when the ray terminates.
bool march_interval(vec3 g_enter, vec3 dg, float s, float e, inout vec3 L, inout float T, inout int taken) {
    float dt = e - s;
    float sigma_t;
    vec3 Lv;
    sample_at(g_enter + (s + 0.5 * dt) * dg, taken, 0, sigma_t, Lv);
    composite(L, T, sigma_t, Lv, dt);
    taken += 1;
    return terminate(T);
}
#endif

#if VOLKIT_MARCH == MARCH_ADAPTIVE
// ---- adaptive steps: the twin of volkit.accel.adaptive -------------------
// Every u_ad_block intervals the step becomes step * min(max, T^-power) with the
// ray's current T; midpoint samples, the last interval shortened to the exit.
uniform float u_ad_power;
uniform float u_ad_max;
uniform int u_ad_block;

void march_adaptive(vec3 o, vec3 d, float t_enter, float chord, out vec3 L, out float T, out int taken,
                    out bool stopped, out float depth) {
    march_begin(t_enter, chord, L, T, taken, stopped, depth);
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
    float t = 0.0;
    float eps = 1e-12 * u_step;
    while (t < chord - eps) {
        float h = u_step * min(u_ad_max, pow(max(T, 1e-30), -u_ad_power));
        float t_block = t;
        for (int j = 0; j < u_ad_block; ++j) {
            float s = t_block + float(j) * h;
            if (!(s < chord - eps)) break;
            float e = min(s + h, chord);
            t = e;
            if (march_interval(g_enter, dg, s, e, L, T, taken)) {
                stopped = true;
                depth = t_enter + e;
                return;
            }
        }
    }
}
#endif

#if VOLKIT_MARCH == MARCH_STORED
// ---- stored per-brick steps: the twin of volkit.accel.stored_steps ------
// The ray walks the bricks of the StepGrid with a 3D DDA (brick coordinates
// b = (p - u_ss_origin) * u_ss_inv_size, faces at integers). In a brick with
// stored step h (< 0: empty, 0: bulk) it takes intervals of min(h, u_ss_cap) ending at
// the brick's exit, a midpoint sample each; an empty brick is crossed without one, a
// bulk (homogeneous) brick in a single interval.
// Rounding slivers of less than 1e-4 step are not marched (float32 positions; the
// CPU uses 1e-9 in float64), which changes the optical depth by at most
// sigma_t * 1e-4 step.
uniform sampler3D u_ss_steps;  // stored step per brick (world units), -1 where empty, 0 where crossed in one
uniform ivec3 u_ss_bricks;     // bricks per axis
uniform vec3 u_ss_origin;      // world position of brick (0, 0, 0)'s corner
uniform vec3 u_ss_inv_size;    // 1 / brick size (world)
uniform float u_ss_cap;        // max_factor * step

void march_stored(vec3 o, vec3 d, float t_enter, float chord, out vec3 L, out float T, out int taken,
                  out bool stopped, out float depth) {
    march_begin(t_enter, chord, L, T, taken, stopped, depth);
    float sliver = 1e-4 * u_step;
    if (!(chord > sliver)) return;
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
    vec3 db = d * u_ss_inv_size;
    vec3 b_enter = (o + t_enter * d - u_ss_origin) * u_ss_inv_size;
    ivec3 b = clamp(ivec3(floor(b_enter)), ivec3(0), u_ss_bricks - 1);
    ivec3 sb = ivec3(sign(db));
    vec3 t_max = vec3(3.0e38), t_delta = vec3(3.0e38);
    for (int a = 0; a < 3; ++a) {
        if (db[a] != 0.0) {
            t_max[a] = (float(b[a] + (db[a] > 0.0 ? 1 : 0)) - b_enter[a]) / db[a];
            t_delta[a] = 1.0 / abs(db[a]);
        }
    }
    float t = 0.0;
    while (chord - t > sliver) {
        float t_b = min(min(min(t_max.x, t_max.y), t_max.z), chord);
        float h = texelFetch(u_ss_steps, b, 0).r;
        if (h < 0.0) {
            t = max(t, t_b);  // empty: nothing to integrate
        } else {
            float hh = h > 0.0 ? min(h, u_ss_cap) : 3.0e38;
            while (t_b - t > sliver) {
                float e = min(t + hh, t_b);
                bool stop = march_interval(g_enter, dg, t, e, L, T, taken);
                t = e;
                if (stop) {
                    stopped = true;
                    depth = t_enter + e;
                    return;
                }
            }
            t = max(t, t_b);
        }
        // the next brick: leave through the nearest face
        int a = t_max.x <= t_max.y ? (t_max.x <= t_max.z ? 0 : 2) : (t_max.y <= t_max.z ? 1 : 2);
        b[a] += sb[a];
        t_max[a] += t_delta[a];
        if (b[a] < 0 || b[a] >= u_ss_bricks[a]) break;
    }
}
#endif

void main() {
    // Pixel (px, py), row py counted from the top (framebuffer rows count from the bottom).
    int px = int(gl_FragCoord.x);
    int py = u_size.y - 1 - int(gl_FragCoord.y);
    // The Camera's ray through the pixel centre (volkit.Camera conventions).
    float u = 2.0 * (float(px) + 0.5) / float(u_size.x) - 1.0;
    float v = 1.0 - 2.0 * (float(py) + 0.5) / float(u_size.y);
    vec3 offset = (u * u_half.x) * u_right + (v * u_half.y) * u_up;
    vec3 o = u_eye, d = u_forward;
    if (u_ortho == 0) d = normalize(u_forward + offset);
    else o = u_eye + offset;

    float t_enter, t_exit;
    intersect_box(o, d, t_enter, t_exit);
    float uj = 0.0;
#if VOLKIT_MARCH != MARCH_CLOSED_FORM && VOLKIT_MARCH != MARCH_ISOSURFACE && VOLKIT_MARCH != MARCH_PATH && VOLKIT_MARCH != MARCH_ADAPTIVE && VOLKIT_MARCH != MARCH_STORED
    if (u_use_jitter != 0) uj = jitter_offset(uint(py * u_size.x + px), u_seed);
#endif
    float chord = t_exit - t_enter;
    int n = chord > 0.0 ? max(int(ceil(chord / u_step + uj - 1e-9)), 1) : 0;
#if VOLKIT_MARCH == MARCH_CLOSED_FORM
    n = min(n, 1);  // one interval over the whole chord
#endif
#ifdef VOLKIT_SNAP_NEAREST
    setup_exact(px, py, uj);
#endif
#if VOLKIT_MARCH == MARCH_ADAPTIVE || VOLKIT_MARCH == MARCH_STORED
    {
        vec3 La;
        float Ta, depth_a;
        int taken_a;
        bool stopped_a;
#if VOLKIT_MARCH == MARCH_ADAPTIVE
        march_adaptive(o, d, t_enter, chord, La, Ta, taken_a, stopped_a, depth_a);
#else
        march_stored(o, d, t_enter, chord, La, Ta, taken_a, stopped_a, depth_a);
#endif
        if (!stopped_a) La += Ta * u_background;
        out_radiance = vec4(La, Ta);
        out_diag = vec4(float(taken_a), depth_a, stopped_a ? 1.0 : 0.0, float(taken_a));
        return;
    }
#endif
#if VOLKIT_MARCH == MARCH_PATH
    {
        rng_key = pcg_hash(uint(py * u_size.x + px) + pcg_hash(u_seed));
        rng_counter = 0u;
        vec3 mean, second;
        path_trace(o, d, mean, second);
        out_radiance = vec4(mean, 1.0);
        out_diag = vec4(second, float(u_spp));
        return;
    }
#endif
#if VOLKIT_MARCH == MARCH_ISOSURFACE
    {
        vec3 Li;
        float Ti, depth_i;
        bool hit;
        isosurface(o, d, t_enter, t_exit, n, Li, Ti, depth_i, hit);
        out_radiance = vec4(Li, Ti);
        out_diag = vec4(hit ? 1.0 : 0.0, depth_i, hit ? 1.0 : 0.0, hit ? 1.0 : 0.0);
        return;
    }
#endif

    vec3 L = vec3(0.0);
    float T = 1.0;
    int taken = 0;      // samples of the CPU's loop, skipped ones included
    int evaluated = 0;  // samples actually evaluated (empty-space skipping leaves some out)
    bool stopped = false;
    float depth = n > 0 ? t_exit : t_enter;
    // Sample points are taken relative to the entry point: g = g_enter + (t - t_enter) dg keeps
    // float32 rounding at the size of the grid, not of the camera distance.
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
#if VOLKIT_MARCH == MARCH_TRAPEZOID
    float sigma_a; vec3 Lv_a;
    if (n > 0) sample_at(g_enter, 0, 1, sigma_a, Lv_a);
#endif
    int k_first = 0;
#if VOLKIT_MARCH == MARCH_MIDPOINT && !defined(VOLKIT_LIGHTS)
    if (n > 2) {  // intervals 0 .. n-2 (march_interior), the last one in the loop below
        k_first = march_interior(n, uj, g_enter, dg, L, T, taken, evaluated, stopped);
        if (stopped) {
            depth = t_enter + (float(k_first) - uj) * u_step;  // the end of the interval that stopped the ray
            n = 0;
        }
    }
#endif
    for (int k = k_first; k < n; ++k) {
        // The interval [s, e] of sample k, as offsets from t_enter:
        // e_0 = 0, e_k = min((k - u) step, chord), the last edge at the chord's end.
        float s = min(max(float(k) - uj, 0.0) * u_step, chord);
        float e = (k + 1 == n) ? chord : min((float(k) + 1.0 - uj) * u_step, chord);
#if VOLKIT_MARCH == MARCH_CLOSED_FORM
        s = 0.0;
        e = chord;
#endif
        float dt = e - s;
        float sigma_t;
        vec3 Lv;
#if VOLKIT_MARCH == MARCH_MIDPOINT || VOLKIT_MARCH == MARCH_CLOSED_FORM
        vec3 g = g_enter + (s + 0.5 * dt) * dg;
#ifdef VOLKIT_SKIP_EMPTY
        int next = skip_empty(g, g_enter, dg, k, n, uj);
        if (next > k) {
            taken += next - k;
            k = next - 1;
            continue;
        }
#endif
#ifdef VOLKIT_LIGHTS
        {
            float value;
            classify(g, value, sigma_t, Lv);
            Lv = lit_radiance(g, value, sigma_t, Lv, d);
        }
#else
        sample_at(g, k, 0, sigma_t, Lv);
#endif
#elif VOLKIT_MARCH == MARCH_LEFT
        sample_at(g_enter + s * dg, k, 1, sigma_t, Lv);
#elif VOLKIT_MARCH == MARCH_ISOSURFACE || VOLKIT_MARCH == MARCH_PATH || VOLKIT_MARCH == MARCH_ADAPTIVE || VOLKIT_MARCH == MARCH_STORED
        sigma_t = 0.0;  // not reached: these return before this loop
        Lv = vec3(0.0);
#else
        float sigma_b; vec3 Lv_b;
        sample_at(g_enter + e * dg, k, 2, sigma_b, Lv_b);  // the end point is the next interval's start
        sigma_t = 0.5 * (sigma_a + sigma_b);
        Lv = 0.5 * (Lv_a + Lv_b);
        sigma_a = sigma_b;
        Lv_a = Lv_b;
#endif
        evaluated += 1;
        composite(L, T, sigma_t, Lv, dt);
        taken += 1;
#if VOLKIT_MARCH != MARCH_CLOSED_FORM
        if (terminate(T)) {  // stop: no more volume, no background
            stopped = true;
            depth = t_enter + e;
            break;
        }
#endif
    }
    if (!stopped) L += T * u_background;
    out_radiance = vec4(L, T);
    out_diag = vec4(float(taken), depth, stopped ? 1.0 : 0.0, float(evaluated));
}
