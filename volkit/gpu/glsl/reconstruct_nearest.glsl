// Slot "reconstruct", nearest-neighbour variant (slide 18).
//
// Same contract as reconstruct_trilinear.glsl. Cell-centred: the node
// floor(g + 0.5) (clamped to the grid) owns the box of half a spacing
// around it, as in volkit.reconstruct.nearest.
//
// Nearest is discontinuous, so a float32 rounding of g at a cell boundary
// could pick the neighbouring voxel. The define below asks the template to
// re-derive, in double precision and with the CPU's exact operations, any
// sample that lies within 1e-3 voxel of a cell boundary or a face; g then
// arrives here already snapped to the CPU's node (see raymarch.glsl).
// CPU twin: volkit.reconstruct.nearest.
#define VOLKIT_SNAP_NEAREST 1
vec4 reconstruct(sampler3D tex, vec3 g) {
    if (!inside_grid(g)) return vec4(0.0);
    vec3 gc = clamp(g, vec3(0.0), vec3(u_shape - 1));
    ivec3 i = min(ivec3(floor(gc + 0.5)), u_shape - 1);
    return texelFetch(tex, i, 0);
}
