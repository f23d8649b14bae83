// march_left_riemann.glsl: the left Riemann sum, one sample at each interval's start.
//
// CPU twin: volkit.march.left_riemann. An interval rule: the hooks of the
// template's shared loop (raymarch.glsl, march_ray).
const bool rule_jitter = true;
const bool rule_terminates = true;

int rule_count(int n) { return n; }

int rule_begin(int n, float uj, float t_enter, vec3 g_enter, vec3 dg, inout vec3 L, inout SPECTRUM T,
               inout int taken, inout int evaluated, inout bool stopped, inout float depth) {
    return 0;
}

void rule_sample(int k, float s, float e, vec3 g_enter, vec3 dg, out SPECTRUM sigma_t, out vec3 Lv) {
    sample_at(g_enter + s * dg, k, 1, sigma_t, Lv);
}
