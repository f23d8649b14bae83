// lights.glsl: single scattering with shadow rays (VOLKIT_LIGHTS), and the light sources
// the surfaces (VOLKIT_SURFACES, surfaces.glsl), gradient shading (VOLKIT_PHONG, shade_phong.glsl) and a
// marcher that shades a surface of its own (VOLKIT_LIGHT_SOURCES, march_iso_medium.glsl) see.
//
// CPU twin: volkit.light.lit_field with volkit.light.shadow_transmittance; the sources:
// volkit._lights (PointLight, DirectionalLight, SpotLight, ProjectiveLight).incident.
//
// Lv(x, w) = Le + albedo * (ambient + sum_lights phase(cos) E T_shadow), only
// where albedo and sigma_t are > 0. Shadow rays march from the sample to the
// box exit (or the light) with the camera rays' midpoint scheme and the same
// early termination; a homogeneous volume uses the closed form. With
// VOLKIT_RGB_EXTINCTION (extinction_rgb.glsl) sigma_t and T_shadow are vec3
// (SPECTRUM): three transmittances to each light, the shadow ray stopping when
// the largest is below the threshold; the surfaces' shading multiplies them in
// per channel too (surfaces.glsl; an isosurface's shading, which takes one, is
// refused with it).
#if defined(VOLKIT_LIGHTS) || defined(VOLKIT_SURFACES) || defined(VOLKIT_PHONG)
#ifndef VOLKIT_LIGHT_SOURCES
#define VOLKIT_LIGHT_SOURCES 1
#endif
#endif

#ifdef VOLKIT_LIGHT_SOURCES
#define MAX_LIGHTS 4
uniform int u_n_lights;
uniform int u_light_kind[MAX_LIGHTS];  // 0 point, 1 directional, 2 spot, 3 projective light
uniform vec3 u_light_vec[MAX_LIGHTS];  // point, spot, projective: position; directional: unit direction of travel
uniform vec3 u_light_rgb[MAX_LIGHTS];  // point, spot, projective: intensity I (E = I(omega) / d^2); directional: irradiance E
uniform vec3 u_light_axis[MAX_LIGHTS]; // spot: the cone's axis; projective: forward
uniform vec3 u_light_right[MAX_LIGHTS];// projective: right
uniform vec3 u_light_up[MAX_LIGHTS];   // projective: up
uniform vec4 u_light_cone[MAX_LIGHTS]; // spot: (cos outer, cos inner, -, -); projective: (-, -, tan_x, tan_y)
uniform sampler2D u_projector;         // the projective light's texture, row 0 the top of the picture
uniform ivec2 u_projector_size;        // its (W, H)
uniform vec3 u_ambient;                // sum of the ambient lights
uniform float u_phase_g;               // Henyey-Greenstein mean cosine (0: isotropic)
uniform float u_shadow_step;
uniform int u_homogeneous;             // 1: Beer's law in closed form along shadow rays
uniform vec3 u_spacing;
#endif

#ifdef VOLKIT_LIGHTS
uniform sampler2D u_albedo;            // albedo table, looked up like u_transfer

vec3 albedo_at(float value) {
    float f = clamp((value - u_domain.x) * u_table_scale, 0.0, float(u_table_size - 1));
    int j = min(int(floor(f)), u_table_size - 2);
    float w = f - float(j);
    return ((1.0 - w) * texelFetch(u_albedo, ivec2(j, 0), 0) + w * texelFetch(u_albedo, ivec2(j + 1, 0), 0)).rgb;
}
#endif

#ifdef VOLKIT_LIGHT_SOURCES
#ifdef VOLKIT_SURFACES
float surface_visibility(vec3 p, vec3 w, float dist);  // surfaces.glsl: slide 38's V
#endif
#ifdef VOLKIT_ISO_OCCLUDES
float iso_visibility(vec3 p, vec3 w, float dist);  // march_iso_medium.glsl: the isosurface's V
#endif

float phase_hg(float c) {
    float g = u_phase_g;
    return (1.0 - g * g) / (12.566370614359172 * pow(1.0 + g * g - 2.0 * g * c, 1.5));
}

// The extinction at world point p: SPECTRUM, per channel with VOLKIT_RGB_EXTINCTION (extinction_rgb.glsl).
SPECTRUM sigma_at(vec3 p) {
    float value, sigma_t;
    vec3 Lv;
    classify((p - u_origin) * u_inv_spacing, value, sigma_t, Lv);
#ifdef VOLKIT_RGB_EXTINCTION
    return extinction_rgb(value);
#else
    return sigma_t;
#endif
}

// One interval j of a shadow ray; true when early termination stops the ray (every channel below the threshold).
bool shadow_interval(int j, int n, float len, vec3 p, vec3 w, float t0, inout SPECTRUM T) {
    float s = float(j) * u_shadow_step;
    float e = (j + 1 == n) ? len : min(s + u_shadow_step, len);
    float dt = e - s;
    T *= exp(-sigma_at(p + (t0 + s + 0.5 * dt) * w) * dt);
    return u_threshold > 0.0 && spectrum_max(T) < u_threshold;
}

// The shadow ray's transmittance towards a light: SPECTRUM, one per channel with VOLKIT_RGB_EXTINCTION.
SPECTRUM shadow_transmittance(vec3 p, vec3 w, float dist) {
    float t0, t1;
    intersect_box(p, w, t0, t1);
    t1 = min(t1, dist);
#ifdef VOLKIT_CLIP
    t1 = min(t1, clip_exit(p, w));  // the removed medium casts no shadow
#endif
    float len = t1 - t0;
    if (!(len > 0.0)) return SPECTRUM(1.0);
    if (u_homogeneous != 0) return exp(-sigma_at(p + (t0 + 0.5 * len) * w) * len);
    int n = max(int(ceil(len / u_shadow_step - 1e-9)), 1);
    SPECTRUM T = SPECTRUM(1.0);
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

// The spot light's cone: smoothstep(cos outer, cos inner, c); a step where they meet.
// CPU twin: volkit._lights.smoothstep (SpotLight.falloff).
float spot_falloff(float c, vec4 cone) {
    float width = cone.y - cone.x;
    if (!(width > 0.0)) return c >= cone.x ? 1.0 : 0.0;
    float t = clamp((c - cone.x) / width, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// The projector's texture at frustum coordinates (x, y) in [-1, 1]: bilinear between texel
// centres, clamped. CPU twin: volkit._lights.ProjectiveLight.lookup.
vec3 projector_lookup(float x, float y) {
    int w = u_projector_size.x, h = u_projector_size.y;
    float col = clamp((x + 1.0) * 0.5 * float(w) - 0.5, 0.0, float(w - 1));
    float row = clamp((1.0 - y) * 0.5 * float(h) - 0.5, 0.0, float(h - 1));
    int c0 = min(int(floor(col)), max(w - 2, 0)), r0 = min(int(floor(row)), max(h - 2, 0));
    int c1 = min(c0 + 1, w - 1), r1 = min(r0 + 1, h - 1);
    float fc = col - float(c0), fr = row - float(r0);
    vec3 top = (1.0 - fc) * texelFetch(u_projector, ivec2(c0, r0), 0).rgb + fc * texelFetch(u_projector, ivec2(c1, r0), 0).rgb;
    vec3 bottom = (1.0 - fc) * texelFetch(u_projector, ivec2(c0, r1), 0).rgb + fc * texelFetch(u_projector, ivec2(c1, r1), 0).rgb;
    return (1.0 - fr) * top + fr * bottom;
}

// Light i seen from p: unit direction w towards it, distance, unshadowed irradiance E
// (point: I / d^2; spot: I * cone / d^2; projective: I * texture / d^2;
// directional: its irradiance, at "infinite" distance).
void light_incident(int i, vec3 p, out vec3 w, out float dist, out vec3 E) {
    int kind = u_light_kind[i];
    if (kind == 1) {
        w = -u_light_vec[i];
        dist = 3.0e38;
        E = u_light_rgb[i];
        return;
    }
    vec3 v = u_light_vec[i] - p;
    dist = max(length(v), 1e-12);
    w = v / dist;
    E = u_light_rgb[i] / (dist * dist);
    if (kind == 2) {
        E *= spot_falloff(dot(-w, u_light_axis[i]), u_light_cone[i]);
    } else if (kind == 3) {
        vec3 q = p - u_light_vec[i];
        float z = dot(q, u_light_axis[i]);
        float x = dot(q, u_light_right[i]) / ((z > 0.0 ? z : 1.0) * u_light_cone[i].z);
        float y = dot(q, u_light_up[i]) / ((z > 0.0 ? z : 1.0) * u_light_cone[i].w);
        E *= (z > 0.0 && abs(x) <= 1.0 && abs(y) <= 1.0) ? projector_lookup(x, y) : vec3(0.0);
    }
}
#endif

#ifdef VOLKIT_LIGHTS

// The light scattered towards the viewer per unit albedo at p, seen along d: ambient + sum phase E T_shadow V
// (LitField.inscattered of volkit/light.py).
vec3 inscattered(vec3 p, vec3 d) {
    vec3 inscatter = u_ambient;
    for (int i = 0; i < u_n_lights; ++i) {
        vec3 w, E;
        float dist;
        light_incident(i, p, w, dist, E);
        SPECTRUM T = shadow_transmittance(p, w, dist);  // per channel for an RGB extinction
#ifdef VOLKIT_SURFACES
        T *= surface_visibility(p, w, dist);
#endif
#ifdef VOLKIT_ISO_OCCLUDES
        T *= iso_visibility(p, w, dist);  // an isosurface in the medium shadows it (march_iso_medium.glsl)
#endif
        inscatter += phase_hg(dot(w, d)) * T * E;
    }
    return inscatter;
}

vec3 lit_radiance(vec3 g, float value, SPECTRUM sigma_t, vec3 Lv, vec3 d) {
    vec3 a = albedo_at(value);
    if (!(max(max(a.r, a.g), a.b) > 0.0 && spectrum_max(sigma_t) > 0.0)) return Lv;
    return Lv + a * inscattered(u_origin + g * u_spacing, d);
}
#endif
