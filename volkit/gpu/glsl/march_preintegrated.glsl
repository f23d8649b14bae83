// march_preintegrated.glsl: the midpoint rule's intervals, each composited whole from a table.
//
// CPU twin: volkit.preintegrate.PreintegratedField (volkit.march.front_to_back with a pre-integrated field).
// An interval rule: the hooks of the template's shared loop (raymarch.glsl,
// march_ray), used with the classify slot classify_preintegrated.glsl
// (classify="preintegrated"). The data value is reconstructed at each interval
// edge (an interval's end is the next one's start, so each once) and the
// segment between the two values is looked up (classify_segment).
const bool rule_jitter = true;
const bool rule_terminates = true;

float rule_front;  // the data value at the current interval's start

int rule_count(int n) { return n; }

int rule_begin(int n, float uj, float t_enter, vec3 g_enter, vec3 dg, inout vec3 L, inout float T,
               inout int taken, inout int evaluated, inout bool stopped, inout float depth) {
    if (n > 0) rule_front = classify_value(g_enter);
    return 0;
}

void rule_sample(int k, float s, float e, vec3 g_enter, vec3 dg, out float sigma_t, out vec3 Lv) {
    float back = classify_value(g_enter + e * dg);
    classify_segment(rule_front, back, e - s, sigma_t, Lv);
    rule_front = back;
}
