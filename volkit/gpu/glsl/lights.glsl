// lights.glsl: single scattering with shadow rays (VOLKIT_LIGHTS).
//
// CPU twin: volkit.light.lit_field with volkit.light.shadow_transmittance.
//
// Lv(x, w) = Le + albedo * (ambient + sum_lights phase(cos) E T_shadow), only
// where albedo and sigma_t are > 0. Shadow rays march from the sample to the
// box exit (or the light) with the camera rays' midpoint scheme and the same
// early termination; a homogeneous volume uses the closed form.
#ifdef VOLKIT_LIGHTS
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
