// surfaces.glsl: opaque surfaces inside the medium, slide 36's trace() behind the volume (VOLKIT_SURFACES).
//
// CPU twin: volkit.surface.SurfaceShader (hits: volkit._surfaces.first_hit, V: volkit._surfaces.visibility,
// shading: volkit.surface.shade).
//
// main() calls surfaces_clip(): the camera ray's chord ends at the first plane, sphere or mesh it hits,
// and g_background (what finish() composites behind the medium) becomes that surface's radiance:
//   albedo * ambient + sum_lights brdf * E * cos theta_i * T_shadow * V
// with the normal turned towards the eye (two-sided), T_shadow the medium's shadow ray
// (lights.glsl) and V = 0 where a surface lies between the point and the light. In a
// coloured medium (VOLKIT_RGB_EXTINCTION, extinction_rgb.glsl) T_shadow is a SPECTRUM (vec3,
// one per channel) and so is the camera ray's T that finish() composites g_background with.
//@include brdf.glsl

#ifdef VOLKIT_SURFACES
#define MAX_SURFACES 8
const float SURFACE_EPS = 1e-4;  // volkit._surfaces.SURFACE_EPS
const float SURFACE_NONE = 3.0e38;
uniform int u_n_surfaces;
uniform int u_surf_kind[MAX_SURFACES];     // 0 plane, 1 sphere, 2 triangle mesh
uniform vec3 u_surf_a[MAX_SURFACES];       // plane: a point on it; sphere: centre; mesh: its box's lower corner
uniform vec4 u_surf_b[MAX_SURFACES];       // plane: (unit normal, -); sphere: (radius, -, -, -); mesh: (upper corner, -)
uniform ivec2 u_surf_tris[MAX_SURFACES];   // mesh: (first row in u_mesh, triangles)
uniform int u_surf_iters;                  // loop iterations of one surfaces_first_hit (surfaces + triangles)
uniform sampler2D u_mesh;                  // the meshes' triangles, one row each: v0, e1, e2, unit normal, and
                                           // a block's box (lo, hi) on its first row (volkit.gpu._meshes)
const int MESH_BLOCK = 32;                 // volkit.gpu._meshes.BLOCK
uniform vec3 u_surf_albedo[MAX_SURFACES];  // diffuse reflectance (Lambert, Blinn-Phong)
uniform vec3 u_surf_spec[MAX_SURFACES];    // Blinn-Phong specular reflectance (0: Lambert)
uniform float u_surf_shine[MAX_SURFACES];  // Blinn-Phong exponent

// Where the ray o + t d (t >= 0) enters the box [lo, hi] (t = 0 from inside), SURFACE_NONE if it misses.
// Conservative, never exact: a zero direction component divides by 1e-30 instead (inside its slab: a huge
// interval; outside: an entry point beyond any hit), and the boxes are widened by SURFACE_EPS, far beyond the
// float32 rounding of these products. No loop (llvmpipe counts loop iterations, volkit.gpu._meshes).
float box_entry(vec3 o, vec3 d, vec3 lo, vec3 hi) {
    vec3 inv = 1.0 / mix(d, vec3(1e-30), equal(d, vec3(0.0)));
    vec3 t0 = (lo - o) * inv, t1 = (hi - o) * inv;
    vec3 tn = min(t0, t1), tf = max(t0, t1);
    float near = max(max(tn.x, tn.y), max(tn.z, 0.0));
    float far = min(min(tf.x, tf.y), tf.z);
    return far >= near ? near : SURFACE_NONE;
}

// Mesh i: the nearest triangle beyond SURFACE_EPS by Moller-Trumbore (CPU twin: volkit._surfaces.Mesh.intersect;
// the first triangle wins a tie, as there). The triangles go in blocks of MESH_BLOCK rows, each with its box in
// texels 4 and 5 of its first row: a block whose box the ray misses, or enters beyond the nearest hit so far
// (every triangle inside lies SURFACE_EPS further), is skipped; the others are tested triangle by triangle.
float mesh_hit(int i, vec3 o, vec3 d, out vec3 n) {
    if (box_entry(o, d, u_surf_a[i], u_surf_b[i].xyz) == SURFACE_NONE) return SURFACE_NONE;
    float best = SURFACE_NONE;
    int which = -1;
    int first = u_surf_tris[i].x, last = u_surf_tris[i].x + u_surf_tris[i].y;
    for (int j0 = first; j0 < last; j0 += MESH_BLOCK) {
        vec3 lo = texelFetch(u_mesh, ivec2(4, j0), 0).xyz, hi = texelFetch(u_mesh, ivec2(5, j0), 0).xyz;
        if (!(box_entry(o, d, lo, hi) < best)) continue;
        for (int j = j0; j < min(j0 + MESH_BLOCK, last); ++j) {
            vec3 v0 = texelFetch(u_mesh, ivec2(0, j), 0).xyz;
            vec3 e1 = texelFetch(u_mesh, ivec2(1, j), 0).xyz;
            vec3 e2 = texelFetch(u_mesh, ivec2(2, j), 0).xyz;
            vec3 p = cross(d, e2);
            float det = dot(e1, p);
            if (!(abs(det) > 1e-14)) continue;
            float inv = 1.0 / det;
            vec3 tv = o - v0;
            float u = dot(tv, p) * inv;
            vec3 q = cross(tv, e1);
            float w = dot(d, q) * inv;
            float t = dot(e2, q) * inv;
            if (u >= 0.0 && w >= 0.0 && u + w <= 1.0 && t > SURFACE_EPS && t < best) {
                best = t;
                which = j;
            }
        }
    }
    if (which >= 0) n = texelFetch(u_mesh, ivec2(3, which), 0).xyz;
    return best;
}

// Surface i along the ray o + t d: t of the first hit beyond SURFACE_EPS (SURFACE_NONE if none), its normal n.
float surface_hit(int i, vec3 o, vec3 d, out vec3 n) {
    n = vec3(0.0, 0.0, 1.0);
    if (u_surf_kind[i] == 2) return mesh_hit(i, o, d, n);
    if (u_surf_kind[i] == 0) {
        n = u_surf_b[i].xyz;
        float denom = dot(d, n);
        if (denom == 0.0) return SURFACE_NONE;
        float t = dot(u_surf_a[i] - o, n) / denom;
        return t > SURFACE_EPS ? t : SURFACE_NONE;
    }
    vec3 oc = o - u_surf_a[i];
    float b = dot(oc, d);
    vec3 perp = oc - b * d;  // the centre's offset from the ray: no cancellation far away
    float r = u_surf_b[i].x;
    float disc = r * r - dot(perp, perp);
    if (disc < 0.0) return SURFACE_NONE;
    float root = sqrt(disc);
    float t = -b - root;
    if (!(t > SURFACE_EPS)) t = -b + root;
    if (!(t > SURFACE_EPS)) return SURFACE_NONE;
    n = (o + t * d - u_surf_a[i]) / r;
    return t;
}

// The nearest surface along the ray: its t (SURFACE_NONE if none), index (-1) and normal.
float surfaces_first_hit(vec3 o, vec3 d, out int index, out vec3 n) {
    float best = SURFACE_NONE;
    index = -1;
    n = vec3(0.0, 0.0, 1.0);
    for (int i = 0; i < u_n_surfaces; ++i) {
        vec3 ni;
        float t = surface_hit(i, o, d, ni);
        if (t < best) {
            best = t;
            index = i;
            n = ni;
        }
    }
    return best;
}

float surface_visibility(vec3 p, vec3 w, float dist) {
    int index;
    vec3 n;
    return surfaces_first_hit(p, w, index, n) >= dist ? 1.0 : 0.0;
}

// Lambert albedo / pi plus the normalised Blinn-Phong lobe of surface i (brdf.glsl).
vec3 surface_brdf(int i, vec3 n, vec3 wi, vec3 wo) {
    return brdf_blinn_phong(u_surf_albedo[i], u_surf_spec[i], u_surf_shine[i], n, wi, wo);
}

vec3 surface_radiance(int i, vec3 p, vec3 n, vec3 wo) {
    if (dot(n, wo) < 0.0) n = -n;  // two-sided: the side the eye sees
    vec3 L = u_surf_albedo[i] * u_ambient;
    for (int k = 0; k < u_n_lights; ++k) {
        vec3 w, E;
        float dist;
        light_incident(k, p, w, dist, E);
        float c = dot(n, w);
        if (!(c > 0.0 && max(max(E.r, E.g), E.b) > 0.0)) continue;
        float V = surface_visibility(p + SURFACE_EPS * n, w, dist);
#ifdef VOLKIT_ISO_OCCLUDES
        V *= iso_visibility(p + SURFACE_EPS * n, w, dist);  // an isosurface in the medium (march_iso_medium.glsl)
#endif
        if (V == 0.0) continue;
        L += surface_brdf(i, n, w, wo) * E * (c * shadow_transmittance(p, w, dist) * V);  // T per channel if RGB
    }
    return L;
}

// Clip the chord [t_enter, t_exit] at the first surface; what lies behind the medium becomes its radiance.
void surfaces_clip(vec3 o, vec3 d, float t_enter, inout float t_exit) {
    int index;
    vec3 n;
    float t = surfaces_first_hit(o, d, index, n);
    if (index < 0) return;
    g_background = surface_radiance(index, o + t * d, n, -d);
    t_exit = max(min(t_exit, t), t_enter);
}
#endif
