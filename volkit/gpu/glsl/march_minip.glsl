// march_minip.glsl: minimum intensity projection, the smallest data value at the ray's samples.
//
// CPU twin: volkit.project.minip (volkit.project.MinimumIntensity). The hooks of
// projection_loop.glsl, which marches the ray.
const bool proj_xray = false;
float proj_start() { return 3.0e38; }
float proj_add(float acc, float value, float dt) { return min(acc, value); }
float proj_value(float acc, float chord) { return acc; }
//@include projection_loop.glsl
