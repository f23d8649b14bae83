// shade_phong.glsl: gradient (Blinn-Phong) shading of the volume (VOLKIT_PHONG).
//
// CPU twin: volkit.shade.PhongField (shading="phong", volkit.shade.Phong).
//
// sample_at() passes every sample's Lv through phong_radiance: the normal is the
// normalised gradient of the reconstructed field (u_gradient holds
// volkit.reconstruct.gradient_volume, reconstructed with the render's filter),
// flipped to face the viewer; Lv' = Lv (k_a + A + k_d sum E max(0, n.l))
// + k_s sum E max(0, n.h)^p over the scene's point, directional, spot and
// projective lights (light_incident of lights.glsl: E = I(omega) / d^2 or the
// directional irradiance; A = u_ambient, the ambient lights' sum), a headlight
// l = v, E = 1 when there are none. Unshaded where |grad| <= u_phong_floor.
// No shadow rays.
#ifdef VOLKIT_PHONG
#ifndef VOLKIT_GRADIENT_TEXTURE  // declared once (classify_post2d.glsl reads it too)
#define VOLKIT_GRADIENT_TEXTURE 1
uniform sampler3D u_gradient;           // (df/dx, df/dy, df/dz) per node, world units
#endif
uniform vec4 u_phong;                   // (k_a, k_d, k_s, shininess)
uniform float u_phong_floor;            // gradient magnitude below which no normal is defined

vec3 phong_radiance(vec3 g, vec3 Lv, vec3 d) {
    vec3 grad = reconstruct(u_gradient, g).xyz;
    float len = length(grad);
    if (!(len > u_phong_floor)) return Lv;
    vec3 v = -d;
    vec3 n = -grad / len;
    if (dot(n, v) < 0.0) n = -n;  // two-sided: the normal faces the viewer
    vec3 p = u_origin + g / u_inv_spacing;
    vec3 diffuse = vec3(0.0), specular = vec3(0.0);
    for (int i = 0; i < max(u_n_lights, 1); ++i) {
        vec3 l = v, E = vec3(1.0);  // no lights: the headlight
        float dist;
        if (u_n_lights > 0) light_incident(i, p, l, dist, E);
        float hl = length(l + v);
        vec3 h = hl > 0.0 ? (l + v) / hl : vec3(0.0);
        diffuse += max(dot(n, l), 0.0) * E;
        specular += pow(max(dot(n, h), 0.0), u_phong.w) * E;
    }
    return Lv * (u_phong.x + u_ambient + u_phong.y * diffuse) + u_phong.z * specular;
}
#endif
