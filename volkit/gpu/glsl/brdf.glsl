// brdf.glsl: the surfaces' BRDF, Lambert albedo / pi plus the normalised Blinn-Phong lobe.
//
// CPU twin: volkit._surfaces.BlinnPhong (volkit._surfaces.Lambert: specular 0).
//
// f = albedo / pi + specular (s + 8) / (8 pi) (n . h)^s, h the half vector of wi and wo.
// Used by surfaces.glsl (the scene's surfaces) and march_iso_medium.glsl (an isosurface).
vec3 brdf_blinn_phong(vec3 albedo, vec3 specular, float s, vec3 n, vec3 wi, vec3 wo) {
    vec3 f = albedo / 3.141592653589793;
    if (max(max(specular.r, specular.g), specular.b) > 0.0) {
        vec3 h = wi + wo;
        h = h / max(length(h), 1e-30);
        float nh = clamp(dot(n, h), 0.0, 1.0);
        f += specular * ((s + 8.0) / (8.0 * 3.141592653589793) * pow(nh, s));
    }
    return f;
}
