// march_preintegrated.glsl: the midpoint rule's intervals, each composited whole from a table.
//
// CPU twin: volkit.preintegrate.PreintegratedField (volkit.march.front_to_back with a pre-integrated field).
// An interval rule: the hooks of the template's shared loop (raymarch.glsl,
// march_ray), used with the classify slot classify_preintegrated.glsl
// (classify="preintegrated"). The data value is reconstructed at each interval
// edge (an interval's end is the next one's start, so each once) and the
// segment between the two values is looked up (classify_segment). Lit
// (VOLKIT_LIGHTS; CPU twin: volkit.preintegrate.LitPreintegratedField), a
// segment that scatters adds its pre-integrated albedo (classify_segment_albedo)
// times the in-scattered light averaged over its two ends (inscattered of
// lights.glsl); the light at an end shared with the previous segment is reused.
const bool rule_jitter = true;
const bool rule_terminates = true;

float rule_front;  // the data value at the current interval's start
#ifdef VOLKIT_LIGHTS
vec3 rule_S_front;           // the in-scattered light there, when rule_S_valid
bool rule_S_valid = false;
#endif

int rule_count(int n) { return n; }

int rule_begin(int n, float uj, float t_enter, vec3 g_enter, vec3 dg, inout vec3 L, inout float T,
               inout int taken, inout int evaluated, inout bool stopped, inout float depth) {
    if (n > 0) rule_front = classify_value(g_enter);
#ifdef VOLKIT_LIGHTS
    rule_S_valid = false;
#endif
    return 0;
}

void rule_sample(int k, float s, float e, vec3 g_enter, vec3 dg, out float sigma_t, out vec3 Lv) {
    float back = classify_value(g_enter + e * dg);
    classify_segment(rule_front, back, e - s, sigma_t, Lv);
#ifdef VOLKIT_LIGHTS
    vec3 a = classify_segment_albedo(rule_front, back, e - s);
    bool scatters = max(max(a.r, a.g), a.b) > 0.0 && sigma_t > 0.0;
    if (scatters) {
        vec3 S_f = rule_S_valid ? rule_S_front : inscattered(u_origin + (g_enter + s * dg) * u_spacing, g_ray_dir);
        vec3 S_b = inscattered(u_origin + (g_enter + e * dg) * u_spacing, g_ray_dir);
        Lv += a * (0.5 * (S_f + S_b));
        rule_S_front = S_b;
    }
    rule_S_valid = scatters;
#endif
    rule_front = back;
}
