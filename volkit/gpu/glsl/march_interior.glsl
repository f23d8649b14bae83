// march_interior.glsl: the midpoint rule's interior intervals, four samples per iteration.
//
// CPU twin: volkit.march.front_to_back (the same samples as the general loop).
//
// When n > 2, interval 0 is [0, (1 - u) step] and intervals k = 1 .. n-2 are
// [(k - u) step, (k + 1 - u) step]: none is clamped to the chord or is the last
// one, so they need none of the general loop's min/max/last-interval bookkeeping.
// Their midpoints lie on the chord, inside the box up to float32 rounding (which
// INSIDE_EPS absorbs anyway), so the reconstruct slot's inside test is skipped
// (g_interior). Samples go four per iteration with the termination test after
// each four; a group that crosses the threshold is rolled back and redone one
// sample at a time, so the ray stops at the very sample the per-sample loop would.
// With empty-space skipping the occupancy under a group's first sample is read
// once per group (a sample in an empty brick adds exactly 0, so a group may
// straddle bricks). Marches k = 0 .. n-2 and returns the next k for the general
// loop (n - 1), or, with stopped = true, the interval after the one that stopped
// the ray. taken/evaluated count as in main().
int march_interior(int n, float uj, vec3 g_enter, vec3 dg, inout vec3 L, inout SPECTRUM T,
                   inout int taken, inout int evaluated, out bool stopped) {
    SPECTRUM sigma_t;
    vec3 Lv;
    g_interior = true;
    stopped = false;
    float e0 = (1.0 - uj) * u_step;
    sample_at(g_enter + (0.5 * e0) * dg, 0, 0, sigma_t, Lv);
    composite(L, T, sigma_t, Lv, e0);
    int k = 1;
    int skipped = 0;
    if (terminate(T)) {
        stopped = true;
    } else {
        vec3 dgs = u_step * dg;
        float half_u = 0.5 - uj;
        int last = n - 1;  // the interval the general loop takes
        while (k + 4 <= last) {
#ifdef VOLKIT_SKIP_EMPTY
            int next = skip_empty(g_enter + (float(k) + half_u) * dgs, g_enter, dg, k, last, uj);
            if (next > k) {
                skipped += next - k;
                k = next;
                continue;
            }
#endif
            vec3 L0 = L;
            SPECTRUM T0 = T;
            sample_at(g_enter + (float(k) + half_u) * dgs, k, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            sample_at(g_enter + (float(k + 1) + half_u) * dgs, k + 1, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            sample_at(g_enter + (float(k + 2) + half_u) * dgs, k + 2, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            sample_at(g_enter + (float(k + 3) + half_u) * dgs, k + 3, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            if (terminate(T)) {  // somewhere in these four: redo them one by one
                L = L0;
                T = T0;
                break;
            }
            k += 4;
        }
        for (; k < last; ++k) {
            sample_at(g_enter + (float(k) + half_u) * dgs, k, 0, sigma_t, Lv);
            composite(L, T, sigma_t, Lv, u_step);
            if (terminate(T)) {
                stopped = true;
                k += 1;
                break;
            }
        }
    }
    g_interior = false;
    taken += k;
    evaluated += k - skipped;
    return k;
}
