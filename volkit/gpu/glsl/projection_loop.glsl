// projection_loop.glsl: the sample loop of the intensity projections and the radiograph.
//
// CPU twin: volkit.project.project (the projections' shared loop). Included by
// march_mip.glsl, march_minip.glsl, march_average.glsl and march_drr.glsl, each
// defining these hooks first:
//   const bool proj_xray                              the radiograph's colour (else the window's grey)
//   float proj_start()                                the accumulator before the first sample
//   float proj_add(float acc, float value, float dt)  one sample: its data value and interval length
//   float proj_value(float acc, float chord)          the projected value of a ray that took samples
// The samples are every marcher's (the midpoints of volkit.march's intervals,
// jitter included); the lights and the optics (sigma_t, Lv) play no part.
// Outputs: radiance = (grey, grey, grey, T); the second target holds
// (samples, depth, projected value, samples), the value where the others keep "terminated".
#define VOLKIT_MARCH_RAY 1
uniform vec2 u_window;    // (lo, 1 / (hi - lo)): data value lo is black, hi white
uniform float u_mu_scale; // the radiograph's attenuation per unit data value

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    float uj = 0.0;
    if (u_use_jitter != 0) uj = jitter_offset(uint(py * u_size.x + px), u_seed);
    float chord = t_exit - t_enter;
    int n = interval_count(chord, uj);
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
    float acc = proj_start();
    for (int k = 0; k < n; ++k) {
        float s = min(max(float(k) - uj, 0.0) * u_step, chord);
        float e = (k + 1 == n) ? chord : min((float(k) + 1.0 - uj) * u_step, chord);
        float value, sigma_t;
        vec3 Lv;
        classify(g_enter + (s + 0.5 * (e - s)) * dg, value, sigma_t, Lv);
        acc = proj_add(acc, value, e - s);
    }
    float v = n > 0 ? proj_value(acc, chord) : 0.0;
    if (proj_xray) {
        float T = exp(-u_mu_scale * v);  // a unit X-ray source behind the volume
        radiance = vec4(n > 0 ? vec3(T) : u_background, T);
    } else {
        vec3 grey = vec3(clamp((v - u_window.x) * u_window.y, 0.0, 1.0));
        radiance = vec4(n > 0 ? grey : u_background, 1.0);
    }
    diag = vec4(float(n), n > 0 ? t_exit : t_enter, v, float(n));
}
