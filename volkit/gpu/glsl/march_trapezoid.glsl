// march_trapezoid.glsl: the trapezoid rule, the two ends of each interval averaged.
//
// CPU twin: volkit.march.trapezoid. An interval rule: the hooks of the
// template's shared loop (raymarch.glsl, march_ray). An interval's end is the
// next one's start, so each point is classified once.
const bool rule_jitter = true;
const bool rule_terminates = true;

SPECTRUM rule_sigma_a;  // the current interval's start point
vec3 rule_Lv_a;

int rule_count(int n) { return n; }

int rule_begin(int n, float uj, float t_enter, vec3 g_enter, vec3 dg, inout vec3 L, inout SPECTRUM T,
               inout int taken, inout int evaluated, inout bool stopped, inout float depth) {
    if (n > 0) sample_at(g_enter, 0, 1, rule_sigma_a, rule_Lv_a);
    return 0;
}

void rule_sample(int k, float s, float e, vec3 g_enter, vec3 dg, out SPECTRUM sigma_t, out vec3 Lv) {
    SPECTRUM sigma_b;
    vec3 Lv_b;
    sample_at(g_enter + e * dg, k, 2, sigma_b, Lv_b);  // the end point is the next interval's start
    sigma_t = 0.5 * (rule_sigma_a + sigma_b);
    Lv = 0.5 * (rule_Lv_a + Lv_b);
    rule_sigma_a = sigma_b;
    rule_Lv_a = Lv_b;
}
