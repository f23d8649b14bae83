// Slot "terminate": early ray termination (slide 42).
//
// Contract:
//     bool terminate(float T)
// Called after every composite step with the transmittance after the
// sample. Returning true stops the ray: L is returned as it is, with
// neither the rest of the volume nor the background (the CPU semantics of
// volkit.march). u_threshold = 0 disables the default test.
// CPU twin: volkit.march.terminate.
bool terminate(float T) {
    return T < u_threshold;
}
