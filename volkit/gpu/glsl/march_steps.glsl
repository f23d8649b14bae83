// march_steps.glsl: one midpoint interval of any length, for marchers that choose their own steps.
//
// CPU twin: volkit.accel.adaptive and volkit.accel.stored_steps (their per-interval step).
//
// The state of a ray before its first sample (depth: the chord's end unless it terminates).
void march_begin(float t_enter, float chord, out vec3 L, out float T, out int taken, out bool stopped, out float depth) {
    L = vec3(0.0);
    T = 1.0;
    taken = 0;
    stopped = false;
    depth = t_enter + max(chord, 0.0);
}

// One interval [s, e] (offsets from t_enter) with its midpoint sample; true when the ray terminates.
bool march_interval(vec3 g_enter, vec3 dg, float s, float e, inout vec3 L, inout float T, inout int taken) {
    float dt = e - s;
    float sigma_t;
    vec3 Lv;
    sample_at(g_enter + (s + 0.5 * dt) * dg, taken, 0, sigma_t, Lv);
    composite(L, T, sigma_t, Lv, dt);
    taken += 1;
    return terminate(T);
}
