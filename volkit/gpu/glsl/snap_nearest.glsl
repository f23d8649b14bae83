// snap_nearest.glsl: exact sample positions for the nearest filter (VOLKIT_SNAP_NEAREST).
//
// CPU twin: volkit.march.interval_edges and volkit.march.intersect_box (their float64 positions).
//
// A float32 g within SNAP_BAND voxels of a cell boundary (or a face) is
// re-derived in double precision with the very operations numpy performs
// (camera ray, slab intersection, interval edges, o + t d, (p - origin) /
// spacing), so the voxel chosen is the CPU's. The marcher's shared loop calls
// setup_exact once per ray and sets nd to its rule's interval count (1 for the
// closed form, whose one interval then spans [ted, txd]). float32 g is off by at most
// a few 1e-5 voxels for grids up to 2048, far inside the band.
#ifdef VOLKIT_SNAP_NEAREST
const float SNAP_BAND = 1e-3;
uniform dvec3 u_eye_d, u_forward_d, u_right_d, u_up_d, u_lower_d, u_upper_d, u_origin_d, u_spacing_d;
uniform dvec2 u_half_d;
uniform double u_step_d;
dvec3 od, dd;
double ted, txd, ud;
int nd;

void setup_exact(int px, int py, float uj) {
    precise double u = 2.0LF * (double(px) + 0.5LF) / double(u_size.x) - 1.0LF;
    precise double v = 1.0LF - 2.0LF * (double(py) + 0.5LF) / double(u_size.y);
    precise dvec3 off = (u * u_half_d.x) * u_right_d + (v * u_half_d.y) * u_up_d;
    if (u_ortho == 0) {
        precise dvec3 dir = u_forward_d + off;
        precise double len = sqrt((dir.x * dir.x + dir.y * dir.y) + dir.z * dir.z);
        dd = dir / len;
        od = u_eye_d;
    } else {
        od = u_eye_d + off;
        dd = u_forward_d;
    }
    precise double near = -1.0e300LF, far = 1.0e300LF;
    for (int a = 0; a < 3; ++a) {
        if (dd[a] == 0.0LF) {
            if (od[a] < u_lower_d[a] || od[a] > u_upper_d[a]) { near = 1.0e300LF; far = -1.0e300LF; }
        } else {
            precise double t0 = (u_lower_d[a] - od[a]) / dd[a];
            precise double t1 = (u_upper_d[a] - od[a]) / dd[a];
            near = max(near, min(t0, t1));
            far = min(far, max(t0, t1));
        }
    }
    ted = max(near, 0.0LF);
    txd = far;
    ud = double(uj);  // a 24-bit value: exact in float and double
    precise double chord = txd - ted;
    nd = chord > 0.0LF ? max(int(ceil(chord / u_step_d + ud - 1e-9LF)), 1) : 0;
}

// which: 0 the midpoint of interval k, 1 its start, 2 its end.
vec3 snap_nearest(vec3 g, int k, int which) {
    vec3 f = fract(g + 0.5);
    bool near_cell = any(lessThan(min(f, 1.0 - f), vec3(SNAP_BAND)));
    bool near_face = any(lessThan(g, vec3(SNAP_BAND))) || any(greaterThan(g, vec3(u_shape - 1) - SNAP_BAND));
    if (!(near_cell || near_face)) return g;
    precise double fk = double(k);
    precise double s = min(ted + max(fk - ud, 0.0LF) * u_step_d, txd);
    precise double e = (k + 1 == nd) ? txd : min(ted + (fk + 1.0LF - ud) * u_step_d, txd);
    precise double t = which == 0 ? s + 0.5LF * (e - s) : (which == 1 ? s : e);
    precise dvec3 gd = (od + t * dd - u_origin_d) / u_spacing_d;
    dvec3 hi = dvec3(u_shape - 1);
    if (any(lessThan(gd, dvec3(-1e-9LF))) || any(greaterThan(gd, hi + 1e-9LF))) return vec3(-1.0e4);
    dvec3 gc = clamp(gd, dvec3(0.0LF), hi);
    return vec3(min(ivec3(floor(gc + 0.5LF)), u_shape - 1));  // the CPU's node, as an exact float
}
#endif
