// Exercise 06: the GLSL compositing slot
// LESSON = "lessons/06_gpu_raymarcher.py"
//
// The GPU ray marcher (volkit.gpu) runs the loop of slide 36 in a fragment
// shader; this slot is its body: composite one interval of length dt with
// extinction sigma_t and volume radiance Lv into the accumulated radiance L
// and transmittance T, front to back:
//
//     b = exp(-sigma_t dt);   L += T (1 - b) Lv;   T *= b
//
// The grader renders a scene with your slot and compares it to the CPU
// reference (volkit.render).

void composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt)
{
    // BEGIN SOLUTION
    float b = exp(-sigma_t * dt);
    L += T * (1.0 - b) * Lv;
    T *= b;
    // END SOLUTION
}
