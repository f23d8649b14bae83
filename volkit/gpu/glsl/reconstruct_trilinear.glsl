// Slot "reconstruct": evaluate a sampled volume at a grid coordinate (slides 18-20).
//
// Contract:
//     vec4 reconstruct(sampler3D tex, vec3 g)
// tex: a 3-D texture whose texel (i, j, k) is the node at grid index
// (i, j, k) (texelFetch(tex, ivec3(i, j, k), 0)); g: the continuous grid
// coordinate of the point, node i at g = i. Returns the reconstructed
// texel value (all four channels; a scalar volume uses .r). Must return 0
// outside the node-centred bounds [0, n - 1]: use the template's
// inside_grid(g). The same function reconstructs the scalar volume and the
// pre-classified 4-channel one.
//
// Manual trilinear (default): the eight neighbouring texels fetched with
// texelFetch and blended by successive lerps along x, y, z in float32,
// weights from the fractional position: no hardware filter weights, so it
// matches volkit.reconstruct.trilinear to float32 rounding.
//
// Optional, for speed: a reconstruct snippet may also define
//     float reconstruct_volume(vec3 g)
// the scalar volume's texel value at g, and #define VOLKIT_RECONSTRUCT_VOLUME
// (otherwise the template defines it as reconstruct(u_volume, g).r). This one
// reads u_volume_quad, whose texel (i, j, k) holds the four nodes
// (i, j, k), (i+1, j, k), (i, j+1, k), (i+1, j+1, k) (clamped at the edge):
// two texelFetch instead of eight, the same lerps, the same bits.
// CPU twin: volkit.reconstruct.trilinear.
vec4 reconstruct(sampler3D tex, vec3 g) {
    if (!inside_grid(g)) return vec4(0.0);
    vec3 gc = clamp(g, vec3(0.0), vec3(u_shape - 1));
    ivec3 i0 = min(ivec3(floor(gc)), u_shape - 2);  // the last node belongs to the last cell
    vec3 w = gc - vec3(i0);
    vec4 c000 = texelFetch(tex, i0, 0);
    vec4 c100 = texelFetch(tex, i0 + ivec3(1, 0, 0), 0);
    vec4 c010 = texelFetch(tex, i0 + ivec3(0, 1, 0), 0);
    vec4 c110 = texelFetch(tex, i0 + ivec3(1, 1, 0), 0);
    vec4 c001 = texelFetch(tex, i0 + ivec3(0, 0, 1), 0);
    vec4 c101 = texelFetch(tex, i0 + ivec3(1, 0, 1), 0);
    vec4 c011 = texelFetch(tex, i0 + ivec3(0, 1, 1), 0);
    vec4 c111 = texelFetch(tex, i0 + ivec3(1, 1, 1), 0);
    vec4 c00 = (1.0 - w.x) * c000 + w.x * c100;  // along x
    vec4 c01 = (1.0 - w.x) * c001 + w.x * c101;
    vec4 c10 = (1.0 - w.x) * c010 + w.x * c110;
    vec4 c11 = (1.0 - w.x) * c011 + w.x * c111;
    vec4 c0 = (1.0 - w.y) * c00 + w.y * c10;     // along y
    vec4 c1 = (1.0 - w.y) * c01 + w.y * c11;
    return (1.0 - w.z) * c0 + w.z * c1;          // along z
}

#define VOLKIT_RECONSTRUCT_VOLUME 1
float reconstruct_volume(vec3 g) {
    if (!inside_grid(g)) return 0.0;
    vec3 gc = clamp(g, vec3(0.0), vec3(u_shape - 1));
    ivec3 i0 = min(ivec3(floor(gc)), u_shape - 2);
    vec3 w = gc - vec3(i0);
    vec4 lo = texelFetch(u_volume_quad, i0, 0);                   // (c000, c100, c010, c110)
    vec4 hi = texelFetch(u_volume_quad, i0 + ivec3(0, 0, 1), 0);  // (c001, c101, c011, c111)
    vec2 a = (1.0 - w.x) * lo.xz + w.x * lo.yw;  // c00, c10: along x
    vec2 b = (1.0 - w.x) * hi.xz + w.x * hi.yw;  // c01, c11
    float c0 = (1.0 - w.y) * a.x + w.y * a.y;    // along y
    float c1 = (1.0 - w.y) * b.x + w.y * b.y;
    return (1.0 - w.z) * c0 + w.z * c1;          // along z
}
