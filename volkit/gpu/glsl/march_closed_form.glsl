// march_closed_form.glsl: one interval over the whole chord, Beer's law in closed form.
//
// CPU twin: volkit.march.closed_form (exact for a homogeneous volume, slides 30-31).
// An interval rule: the hooks of the template's shared loop (raymarch.glsl,
// march_ray). No jitter and no early termination: the one interval is [0, chord].
const bool rule_jitter = false;
const bool rule_terminates = false;

int rule_count(int n) { return min(n, 1); }

int rule_begin(int n, float uj, float t_enter, vec3 g_enter, vec3 dg, inout vec3 L, inout SPECTRUM T,
               inout int taken, inout int evaluated, inout bool stopped, inout float depth) {
    return 0;
}

void rule_sample(int k, float s, float e, vec3 g_enter, vec3 dg, out SPECTRUM sigma_t, out vec3 Lv) {
    sample_at(g_enter + (s + 0.5 * (e - s)) * dg, k, 0, sigma_t, Lv);
}
