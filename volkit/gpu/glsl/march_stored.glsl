// march_stored.glsl: stored per-brick steps, walked with a brick DDA.
//
// CPU twin: volkit.accel.stored_steps (volkit.accel.StepGrid).
//
// The ray walks the bricks of the StepGrid with a 3D DDA (brick coordinates
// b = (p - u_ss_origin) * u_ss_inv_size, faces at integers). In a brick with
// stored step h (< 0: empty, 0: bulk) it takes intervals of min(h, u_ss_cap) ending at
// the brick's exit, a midpoint sample each; an empty brick is crossed without one, a
// bulk (homogeneous) brick in a single interval.
// Rounding slivers of less than 1e-4 step are not marched (float32 positions; the
// CPU uses 1e-9 in float64), which changes the optical depth by at most
// sigma_t * 1e-4 step.
// A marcher with its own loop: it defines VOLKIT_MARCH_RAY and march_ray (raymarch.glsl).
#define VOLKIT_MARCH_RAY 1
//@include march_steps.glsl
uniform sampler3D u_ss_steps;  // stored step per brick (world units), -1 where empty, 0 where crossed in one
uniform ivec3 u_ss_bricks;     // bricks per axis
uniform vec3 u_ss_origin;      // world position of brick (0, 0, 0)'s corner
uniform vec3 u_ss_inv_size;    // 1 / brick size (world)
uniform float u_ss_cap;        // max_factor * step

void march_stored(vec3 o, vec3 d, float t_enter, float chord, out vec3 L, out float T, out int taken,
                  out bool stopped, out float depth) {
    march_begin(t_enter, chord, L, T, taken, stopped, depth);
    float sliver = 1e-4 * u_step;
    if (!(chord > sliver)) return;
    vec3 dg = d * u_inv_spacing;
    vec3 g_enter = (o + t_enter * d - u_origin) * u_inv_spacing;
    vec3 db = d * u_ss_inv_size;
    vec3 b_enter = (o + t_enter * d - u_ss_origin) * u_ss_inv_size;
    ivec3 b = clamp(ivec3(floor(b_enter)), ivec3(0), u_ss_bricks - 1);
    ivec3 sb = ivec3(sign(db));
    vec3 t_max = vec3(3.0e38), t_delta = vec3(3.0e38);
    for (int a = 0; a < 3; ++a) {
        if (db[a] != 0.0) {
            t_max[a] = (float(b[a] + (db[a] > 0.0 ? 1 : 0)) - b_enter[a]) / db[a];
            t_delta[a] = 1.0 / abs(db[a]);
        }
    }
    float t = 0.0;
    while (chord - t > sliver) {
        float t_b = min(min(min(t_max.x, t_max.y), t_max.z), chord);
        float h = texelFetch(u_ss_steps, b, 0).r;
        if (h < 0.0) {
            t = max(t, t_b);  // empty: nothing to integrate
        } else {
            float hh = h > 0.0 ? min(h, u_ss_cap) : 3.0e38;
            while (t_b - t > sliver) {
                float e = min(t + hh, t_b);
                bool stop = march_interval(g_enter, dg, t, e, L, T, taken);
                t = e;
                if (stop) {
                    stopped = true;
                    depth = t_enter + e;
                    return;
                }
            }
            t = max(t, t_b);
        }
        // the next brick: leave through the nearest face
        int a = t_max.x <= t_max.y ? (t_max.x <= t_max.z ? 0 : 2) : (t_max.y <= t_max.z ? 1 : 2);
        b[a] += sb[a];
        t_max[a] += t_delta[a];
        if (b[a] < 0 || b[a] >= u_ss_bricks[a]) break;
    }
}

void march_ray(int px, int py, vec3 o, vec3 d, float t_enter, float t_exit, out vec4 radiance, out vec4 diag) {
    vec3 L;
    float T, depth;
    int taken;
    bool stopped;
    march_stored(o, d, t_enter, t_exit - t_enter, L, T, taken, stopped, depth);
    finish(L, T, taken, taken, stopped, depth, radiance, diag);
}
