// march_isosurface.glsl: the ray-cast isosurface.
//
// CPU twin: volkit.iso.raycast_isosurface (hits: volkit.iso.isosurface_hit, shading: volkit.iso.shade).
//
// Samples at t_enter + k step (the last at t_exit); the first pair on opposite
// sides of the level brackets the hit, refined by 40 bisections; shaded with
// the central-difference gradient of the reconstructed value (two-sided
// Lambert, headlight or a fixed light, plus ambient).
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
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
        L = g_background;  // u_background, or the surface behind (surfaces.glsl)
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

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    vec3 L;
    float T, depth;
    bool hit;
    isosurface(o, d, t_enter, t_exit, interval_count(t_exit - t_enter, 0.0), L, T, depth, hit);
    radiance = vec4(L, T);
    diag = vec4(hit ? 1.0 : 0.0, depth, hit ? 1.0 : 0.0, hit ? 1.0 : 0.0);
}
