// Slot "composite": one step of front-to-back emission-absorption (slide 36).
//
// Contract (exercises rely on it exactly):
//     void composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt)
// L: radiance gathered so far (starts at 0), T: transmittance so far (starts
// at 1), sigma_t: extinction at the sample (1 / world unit), Lv: the volume
// radiance at the sample (RGB), dt: the length of the sample's interval.
// The snippet updates L and T for this interval and nothing else:
//     float b = exp(-sigma_t * dt);  L += T * (1.0 - b) * Lv;  T *= b;
// Early termination is NOT done here: the template calls the "terminate"
// slot right after, and adds the background after the loop.
// CPU twin: volkit.march.composite (the step inside volkit.march.front_to_back).
void composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt) {
    float b = exp(-sigma_t * dt);
    L += T * (1.0 - b) * Lv;
    T *= b;
}
