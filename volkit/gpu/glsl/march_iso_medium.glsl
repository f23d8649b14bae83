// march_iso_medium.glsl: an isosurface inside the medium, lit by the scene's lights.
//
// CPU twin: volkit.iso_medium.IsoInMedium (isosurface_in_medium; the shading: volkit.surface.shade).
//
// The first crossing of u_iso_level in [t_enter, t_exit] (iso_hit.glsl, 40 bisections)
// ends the chord; the medium in front of it is the midpoint rule's shared loop
// (march_midpoint.glsl's hooks, raymarch.glsl's march_chord: lit, shaded, skipped as
// for march="front_to_back"), and what lies behind it, g_background, is the surface:
//   albedo * ambient + sum_lights brdf * E * cos theta_i * T_shadow * V
// with the normal of the value's central differences turned to the eye, T_shadow the
// shadow ray through the medium (lights.glsl) and V = 0 where the isosurface itself
// (a crossing along the shadow ray, iso_visibility) or a scene surface (surfaces.glsl)
// lies between the point and the light; with no light sources a headlight (E = pi,
// unshadowed). A hit pixel is opaque: T = 0, terminated. The isosurface shadows the lit
// medium too: VOLKIT_ISO_OCCLUDES puts iso_visibility into lights.glsl's shadow rays.
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray, and
// VOLKIT_MARCH_CHORD for the shared loop (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
#define VOLKIT_MARCH_CHORD 1
//@include march_midpoint.glsl
//@include iso_hit.glsl
//@include brdf.glsl
uniform float u_iso_level;
uniform vec3 u_iso_albedo;  // the material's diffuse reflectance (Lambert, Blinn-Phong)
uniform vec3 u_iso_spec;    // Blinn-Phong specular reflectance (0: Lambert)
uniform float u_iso_shine;  // Blinn-Phong exponent
uniform float u_grad_step;  // world units
const float ISO_EPS = 1e-4;  // volkit._surfaces.SURFACE_EPS: shadow rays leave the surface this far along n
const float HEADLIGHT_IRRADIANCE = 3.141592653589793;  // volkit.iso_medium.HEADLIGHT_IRRADIANCE

void march_chord(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag);

// V of the isosurface: 0 where the level is crossed between p and the light (sampled at u_step, no bisection),
// the occluder _IsoOccluder.intersect of volkit/iso_medium.py.
float iso_visibility(vec3 p, vec3 w, float dist) {
    float t0, t1, t;
    intersect_box(p, w, t0, t1);
#ifdef VOLKIT_CLIP
    t1 = min(t1, clip_exit(p, w));  // the cut-away isosurface casts no shadow
#endif
    if (!iso_crossing(p, w, t0, t1, interval_count(t1 - t0, 0.0), u_iso_level, 0, t)) return 1.0;
    return t >= dist ? 1.0 : 0.0;
}

// The material's BRDF (brdf.glsl).
vec3 iso_brdf(vec3 n, vec3 wi, vec3 wo) {
    return brdf_blinn_phong(u_iso_albedo, u_iso_spec, u_iso_shine, n, wi, wo);
}

vec3 iso_radiance(vec3 p, vec3 g, vec3 wo) {
    vec3 n = g / max(length(g), 1e-30);
    if (dot(n, wo) < 0.0) n = -n;  // two-sided: the side the eye sees
    vec3 L = u_iso_albedo * u_ambient;
    for (int k = 0; k < u_n_lights; ++k) {
        vec3 w, E;
        float dist;
        light_incident(k, p, w, dist, E);
        float c = dot(n, w);
        if (!(c > 0.0 && max(max(E.r, E.g), E.b) > 0.0)) continue;
        vec3 q = p + ISO_EPS * n;
        float V = iso_visibility(q, w, dist);
#ifdef VOLKIT_SURFACES
        V *= surface_visibility(q, w, dist);
#endif
        if (V == 0.0) continue;
        L += iso_brdf(n, w, wo) * E * (c * shadow_transmittance(p, w, dist) * V);
    }
    if (u_n_lights == 0) L += iso_brdf(n, wo, wo) * (HEADLIGHT_IRRADIANCE * max(dot(n, wo), 0.0));
    return L;
}

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    float t_hit;
    bool hit = iso_crossing(o, d, t_enter, t_exit, interval_count(t_exit - t_enter, 0.0), u_iso_level, 40, t_hit);
    if (hit) {
        vec3 p = o + t_hit * d;
        g_background = iso_radiance(p, iso_gradient(p, u_grad_step), -d);
        t_exit = t_hit;
    }
    march_chord(px, py, o, d, t_enter, t_exit, radiance, diag);
    if (hit) {  // opaque: nothing behind the surface is seen
        radiance.a = 0.0;
        diag.z = 1.0;
    }
}
