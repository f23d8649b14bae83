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
//   march        the marcher: its rule's hooks, or its own march_ray   march_*.glsl
//                (picked by volkit.gpu._marchers.MARCHERS, the GPU dispatch table)
//
// march_ray() below is the pseudo-code of slide 36 with the sample
// positions of volkit.march: interval edges e_0 = t_enter,
// e_k = min(t_enter + (k - u) * step, t_exit), n = ceil(len / step + u)
// intervals, one sample per interval where the marcher's rule says (the
// rule_* hooks of march_midpoint.glsl, march_left_riemann.glsl, ...). A
// marcher with a loop of its own (isosurface, path tracing, adaptive and
// stored steps) defines VOLKIT_MARCH_RAY and its own march_ray() instead
// (and VOLKIT_MARCH_CHORD to call the shared loop, march_chord, for a chord).
// Lines "//@include FILE.glsl" paste a shipped file (once per shader).
//
// Python prepends "#version ...", the marcher's defines, VOLKIT_SKIP_EMPTY when
// empty-space skipping is on (shipped stages, midpoint rule),
// VOLKIT_LIGHTS for lit scenes (single scattering with shadow rays),
// VOLKIT_SURFACES for scenes with opaque surfaces (surfaces.glsl),
// VOLKIT_CLIP for clipping planes (clip_planes.glsl), VOLKIT_PHONG for
// gradient shading (shade_phong.glsl) and VOLKIT_RGB_EXTINCTION for an
// extinction per RGB channel (extinction_rgb.glsl: SPECTRUM, the type of
// sigma_t and T in the shared loop, is then vec3, else float).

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

layout(location = 0) out vec4 out_radiance;  // (L.r, L.g, L.b, T) (RGB extinction: T's largest channel)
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

//@include extinction_rgb.glsl

//@include snap_nearest.glsl

//@include intersect_box.glsl

//@include clip_planes.glsl

// The direction of the ray being marched (lit samples scatter light into it).
vec3 g_ray_dir;

// What lies behind the marched medium: u_background, or the radiance of the first surface the
// ray hits (surfaces.glsl, VOLKIT_SURFACES: slide 36's trace()).
vec3 g_background;

//@include lights.glsl

//@include surfaces.glsl

//@include shade_phong.glsl

// The classified volume at grid point g, the k-th interval's point "which"
// (0 its midpoint, 1 its start, 2 its end); with lights, the light it scatters.
void sample_at(vec3 g, int k, int which, out SPECTRUM sigma_t, out vec3 Lv) {
#ifdef VOLKIT_SNAP_NEAREST
    g = snap_nearest(g, k, which);
#endif
    float value;
#ifdef VOLKIT_RGB_EXTINCTION
    float sigma_any;
    classify(g, value, sigma_any, Lv);
    sigma_t = extinction_rgb(value);  // the extinction per channel (extinction_rgb.glsl)
#else
    classify(g, value, sigma_t, Lv);
#endif
#ifdef VOLKIT_LIGHTS
    Lv = lit_radiance(g, value, sigma_t, Lv, g_ray_dir);
#endif
#ifdef VOLKIT_PHONG
    Lv = phong_radiance(g, Lv, g_ray_dir);  // gradient shading instead of shadow rays (shade_phong.glsl)
#endif
}

//@include skip_empty.glsl

// Intervals of a chord of length chord > 0 (0 for a ray that misses the box).
int interval_count(float chord, float uj) {
    return chord > 0.0 ? max(int(ceil(chord / u_step + uj - 1e-9)), 1) : 0;
}

// A marched ray's outputs: the background behind it unless it terminated, and the diagnostics.
void finish(vec3 L, SPECTRUM T, int taken, int evaluated, bool stopped, float depth, out vec4 radiance, out vec4 diag) {
    if (!stopped) L += T * g_background;
#ifdef VOLKIT_RGB_EXTINCTION
    radiance = vec4(L, spectrum_max(T));
    out_transmittance = vec4(T, 0.0);  // the third target: T per channel
#else
    radiance = vec4(L, T);
#endif
    diag = vec4(float(taken), depth, stopped ? 1.0 : 0.0, float(evaluated));
}

//@slot march

#if !defined(VOLKIT_MARCH_RAY) || defined(VOLKIT_MARCH_CHORD)
// ---- the shared loop: slide 36 with the rule's hooks -----------------------
// The rule (the march slot) defines:
//   const bool rule_jitter       the rule takes the render's jitter offset u
//   const bool rule_terminates   early ray termination after each interval
//   int  rule_count(int n)       the intervals it marches of the chord's n
//   int  rule_begin(...)         work before the loop; returns the first interval the loop takes
//   void rule_sample(...)        sigma_t and Lv of interval k = [s, e] (offsets from t_enter)
// (T and sigma_t are SPECTRUM: float, or vec3 with VOLKIT_RGB_EXTINCTION for the rules that carry it)
// A marcher with a loop of its own that marches a chord with a rule too (march_iso_medium.glsl)
// defines VOLKIT_MARCH_CHORD and the rule's hooks, and calls march_chord.
void march_chord(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    float uj = 0.0;
    if (rule_jitter && u_use_jitter != 0) uj = jitter_offset(uint(py * u_size.x + px), u_seed);
    float chord = t_exit - t_enter;
    int n = rule_count(interval_count(chord, uj));
#ifdef VOLKIT_SNAP_NEAREST
    setup_exact(px, py, uj);
    nd = rule_count(nd);
#endif
    vec3 L = vec3(0.0);
    SPECTRUM T = SPECTRUM(1.0);
    int taken = 0;      // samples of the CPU's loop, skipped ones included
    int evaluated = 0;  // samples actually evaluated (empty-space skipping leaves some out)
    bool stopped = false;
    float depth = n > 0 ? t_exit : t_enter;
    // Sample points are taken relative to the entry point: g = g_enter + (t - t_enter) dg keeps
    // float32 rounding at the size of the grid, not of the camera distance.
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
    int k_first = rule_begin(n, uj, t_enter, g_enter, dg, L, T, taken, evaluated, stopped, depth);
    for (int k = k_first; k < n; ++k) {
        // The interval [s, e] of sample k, as offsets from t_enter:
        // e_0 = 0, e_k = min((k - u) step, chord), the last edge at the chord's end.
        float s = min(max(float(k) - uj, 0.0) * u_step, chord);
        float e = (k + 1 == n) ? chord : min((float(k) + 1.0 - uj) * u_step, chord);
        float dt = e - s;
#ifdef VOLKIT_SKIP_EMPTY
        // (only with rules that sample midpoints: skip_empty tests the brick of the midpoint)
        int next = skip_empty(g_enter + (s + 0.5 * dt) * dg, g_enter, dg, k, n, uj);
        if (next > k) {
            taken += next - k;
            k = next - 1;
            continue;
        }
#endif
        SPECTRUM sigma_t;
        vec3 Lv;
        rule_sample(k, s, e, g_enter, dg, sigma_t, Lv);
        evaluated += 1;
        composite(L, T, sigma_t, Lv, dt);
        taken += 1;
        if (rule_terminates && terminate(T)) {  // stop: no more volume, no background
            stopped = true;
            depth = t_enter + e;
            break;
        }
    }
    finish(L, T, taken, evaluated, stopped, depth, radiance, diag);
}
#endif

#ifndef VOLKIT_MARCH_RAY
void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    march_chord(px, py, o, d, t_enter, t_exit, radiance, diag);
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
    g_ray_dir = d;
    g_background = u_background;

    float t_enter, t_exit;
    intersect_box(o, d, t_enter, t_exit);
#ifdef VOLKIT_CLIP
    clip_interval(o, d, t_enter, t_exit);  // the cut-away (clip_planes.glsl), before the surfaces
#endif
#ifdef VOLKIT_SURFACES
    surfaces_clip(o, d, t_enter, t_exit);
#endif
    march_ray(px, py, o, d, t_enter, t_exit, out_radiance, out_diag);
}
