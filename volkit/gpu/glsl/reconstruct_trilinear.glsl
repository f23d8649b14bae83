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
