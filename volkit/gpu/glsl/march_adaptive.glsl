// march_adaptive.glsl: steps that grow as the ray's transmittance falls.
//
// CPU twin: volkit.accel.adaptive.
//
// Every u_ad_block intervals the step becomes step * min(max, T^-power) with the
// ray's current T; midpoint samples, the last interval shortened to the exit.
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
//@include march_steps.glsl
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

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    vec3 L;
    float T, depth;
    int taken;
    bool stopped;
    march_adaptive(o, d, t_enter, t_exit - t_enter, L, T, taken, stopped, depth);
    finish(L, T, taken, taken, stopped, depth, radiance, diag);
}
