// extinction_rgb.glsl: an extinction per RGB channel (VOLKIT_RGB_EXTINCTION), a medium that tints what lies behind it.
//
// CPU twin: volkit.march.composite and volkit.march.terminate on (N, K, 3) arrays (the reference marchers with
// one transmittance per channel), volkit.classify.post of a TransferFunction with sigma_t of shape (n, 3).
//
// SPECTRUM is the type of sigma_t and T in the shared loop and the shadow rays: vec3 here, float otherwise (so the
// scalar shader computes what it did without this file; spectrum_max is then the identity). The slots keep their scalar contracts; with VOLKIT_RGB_EXTINCTION:
//   * sample_at takes the extinction from u_extinction (transfer.table(n)'s three sigma columns, looked up like the
//     transfer slot's table), the classify slot's sigma_t is not used;
//   * composite(L, T, sigma_t, Lv, dt) for vec3 T and sigma_t is slide 36 per channel (overloading the slot's);
//   * terminate(T) for vec3 T tests the largest channel with the slot's terminate (as the CPU does);
//   * lights.glsl's shadow rays carry a SPECTRUM T too (spectrum_max, the identity for a float, stops them).
#ifdef VOLKIT_RGB_EXTINCTION
#define SPECTRUM vec3
uniform sampler2D u_extinction;  // (sigma_r, sigma_g, sigma_b, 0) per table entry, u_table_size texels
layout(location = 2) out vec4 out_transmittance;  // (T.r, T.g, T.b, 0)

float spectrum_max(vec3 T) { return max(T.r, max(T.g, T.b)); }

// The piecewise-linear lookup of transfer_table.glsl, on the extinction table.
vec3 extinction_rgb(float value) {
    float f = clamp((value - u_domain.x) * u_table_scale, 0.0, float(u_table_size - 1));
    int j = min(int(floor(f)), u_table_size - 2);
    float w = f - float(j);
    vec3 a = texelFetch(u_extinction, ivec2(j, 0), 0).rgb;
    vec3 b = texelFetch(u_extinction, ivec2(j + 1, 0), 0).rgb;
    return (1.0 - w) * a + w * b;
}

void composite(inout vec3 L, inout vec3 T, vec3 sigma_t, vec3 Lv, float dt) {
    vec3 b = exp(-sigma_t * dt);
    L += T * (1.0 - b) * Lv;
    T *= b;
}

bool terminate(vec3 T) { return terminate(spectrum_max(T)); }
#else
#define SPECTRUM float
float spectrum_max(float T) { return T; }
#endif
