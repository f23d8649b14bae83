// march_midpoint.glsl: the midpoint rule, front-to-back (slide 36).
//
// CPU twin: volkit.march.front_to_back. An interval rule: the hooks of the
// template's shared loop (raymarch.glsl, march_ray). One sample at each
// interval's midpoint. Unlit, the intervals before the last are taken first by
// march_interior (the same samples with less bookkeeping; see there).
//@include march_interior.glsl

const bool rule_jitter = true;
const bool rule_terminates = true;

int rule_count(int n) { return n; }

int rule_begin(int n, float uj, float t_enter, vec3 g_enter, vec3 dg, inout vec3 L, inout SPECTRUM T,
               inout int taken, inout int evaluated, inout bool stopped, inout float depth) {
#ifndef VOLKIT_LIGHTS
    if (n > 2) {  // intervals 0 .. n-2 (march_interior), the last one in the loop
        int k = march_interior(n, uj, g_enter, dg, L, T, taken, evaluated, stopped);
        if (stopped) {
            depth = t_enter + (float(k) - uj) * u_step;  // the end of the interval that stopped the ray
            return n;
        }
        return k;
    }
#endif
    return 0;
}

void rule_sample(int k, float s, float e, vec3 g_enter, vec3 dg, out SPECTRUM sigma_t, out vec3 Lv) {
    sample_at(g_enter + (s + 0.5 * (e - s)) * dg, k, 0, sigma_t, Lv);
}
