// march_mip.glsl: maximum intensity projection, the largest data value at the ray's samples.
//
// CPU twin: volkit.project.mip (volkit.project.MaximumIntensity). The hooks of
// projection_loop.glsl, which marches the ray.
const bool proj_xray = false;
float proj_start() { return -3.0e38; }
float proj_add(float acc, float value, float dt) { return max(acc, value); }
float proj_value(float acc, float chord) { return acc; }
//@include projection_loop.glsl
