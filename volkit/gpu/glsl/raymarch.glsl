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
//@include snap_nearest.glsl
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
//@include skip_empty.glsl
#endif

#if VOLKIT_MARCH == MARCH_MIDPOINT && !defined(VOLKIT_LIGHTS)
//@include march_interior.glsl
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
//@include lights.glsl
#endif

#if VOLKIT_MARCH == MARCH_ISOSURFACE
//@include march_isosurface.glsl
#endif

#if VOLKIT_MARCH == MARCH_PATH
//@include march_path.glsl
#endif

#if VOLKIT_MARCH == MARCH_ADAPTIVE || VOLKIT_MARCH == MARCH_STORED
//@include march_steps.glsl
#endif

#if VOLKIT_MARCH == MARCH_ADAPTIVE
//@include march_adaptive.glsl
#endif

#if VOLKIT_MARCH == MARCH_STORED
//@include march_stored.glsl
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
        out_diag = vec4(second, g_sigma_seen);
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
