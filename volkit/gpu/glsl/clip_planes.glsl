// clip_planes.glsl: clipping planes, the cut-away render option (VOLKIT_CLIP).
//
// CPU twin: volkit.clip.clip_interval and volkit.clip.exit_distance.
//
// Plane i keeps the points x with dot(u_clip_normal[i], x) >= u_clip_offset[i]
// (unit normals). main() clips the camera ray's box interval to the kept
// half-spaces in closed form before the marcher runs (so every marcher sees the
// cut); lit shadow rays end where they leave the kept region (clip_exit).
#ifdef VOLKIT_CLIP
#define MAX_CLIP 8
uniform int u_n_clip;
uniform vec3 u_clip_normal[MAX_CLIP];
uniform float u_clip_offset[MAX_CLIP];

void clip_interval(vec3 o, vec3 d, inout float t_enter, inout float t_exit) {
    for (int i = 0; i < u_n_clip; ++i) {
        float a = dot(u_clip_normal[i], d);
        float b = u_clip_offset[i] - dot(u_clip_normal[i], o);
        if (a > 0.0) t_enter = max(t_enter, b / a);
        else if (a < 0.0) t_exit = min(t_exit, b / a);
        else if (b > 0.0) t_exit = -3.0e38;  // parallel, on the removed side
    }
}

float clip_exit(vec3 p, vec3 w) {
    float out_t = 3.0e38;
    for (int i = 0; i < u_n_clip; ++i) {
        float a = dot(u_clip_normal[i], w);
        if (a < 0.0) out_t = min(out_t, max((u_clip_offset[i] - dot(u_clip_normal[i], p)) / a, 0.0));
    }
    return out_t;
}
#endif
