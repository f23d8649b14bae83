// march_average.glsl: average intensity projection, the line integral over the chord length.
//
// CPU twin: volkit.project.average (volkit.project.AverageIntensity). The hooks of
// projection_loop.glsl, which marches the ray: the midpoint rule, sum value * dt.
const bool proj_xray = false;
float proj_start() { return 0.0; }
float proj_add(float acc, float value, float dt) { return acc + value * dt; }
float proj_value(float acc, float chord) { return acc / chord; }
//@include projection_loop.glsl
