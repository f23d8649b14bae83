// march_drr.glsl: digitally reconstructed radiograph, exp(-mu_scale * line integral).
//
// CPU twin: volkit.project.drr (volkit.project.Radiograph). The hooks of
// projection_loop.glsl, which marches the ray: the midpoint rule of the line
// integral p = sum value * dt, the image T = exp(-u_mu_scale p).
const bool proj_xray = true;
float proj_start() { return 0.0; }
float proj_add(float acc, float value, float dt) { return acc + value * dt; }
float proj_value(float acc, float chord) { return acc; }
//@include projection_loop.glsl
