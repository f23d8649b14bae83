// march_isosurface.glsl: the ray-cast isosurface.
//
// CPU twin: volkit.iso.raycast_isosurface (hits: volkit.iso.isosurface_hit, shading: volkit.iso.shade).
//
// Samples at t_enter + k step (the last at t_exit); the first pair on opposite
// sides of the level brackets the hit, refined by 40 bisections (iso_hit.glsl); shaded with
// the central-difference gradient of the reconstructed value (two-sided
// Lambert, headlight or a fixed light, plus ambient).
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
//@include iso_hit.glsl
uniform float u_iso_level;
uniform vec3 u_iso_color;
uniform float u_iso_ambient;
uniform int u_iso_headlight;
uniform vec3 u_iso_light;   // unit direction the light travels (when not a headlight)
uniform float u_grad_step;  // world units

void isosurface(vec3 o, vec3 d, float t_enter, float t_exit, int n, out vec3 L, out float T, out float depth, out bool hit) {
    hit = iso_crossing(o, d, t_enter, t_exit, n, u_iso_level, 40, depth);
    if (!hit) {
        L = g_background;  // u_background, or the surface behind (surfaces.glsl)
        T = 1.0;
        depth = t_exit;
        return;
    }
    vec3 g = iso_gradient(o + depth * d, u_grad_step);
    vec3 nrm = g / max(length(g), 1e-30);
    vec3 l = u_iso_headlight != 0 ? -d : -u_iso_light;
    float lambert = abs(dot(nrm, l));
    L = u_iso_color * (u_iso_ambient + (1.0 - u_iso_ambient) * lambert);
    T = 0.0;
}

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    vec3 L;
    float T, depth;
    bool hit;
    isosurface(o, d, t_enter, t_exit, interval_count(t_exit - t_enter, 0.0), L, T, depth, hit);
    radiance = vec4(L, T);
    diag = vec4(hit ? 1.0 : 0.0, depth, hit ? 1.0 : 0.0, hit ? 1.0 : 0.0);
}
