// minimal.glsl: the bare ray marcher the benchmark compares against (not used for rendering).
//
// The least a fragment-shader ray marcher can do per sample: one hardware-
// filtered volume fetch, one hardware-filtered transfer lookup, one
// front-to-back step, fixed step count from the box chord, no slots, no
// jitter, no diagnostics, no exact-position bookkeeping. The ratio of the
// real renderer's samples per second to this one's is what the template's
// generality costs (benchmarks/bench_gpu.py). Uses the uniforms of raymarch.glsl.
uniform sampler3D u_volume;
uniform sampler2D u_transfer;
uniform ivec3 u_shape;
uniform vec3 u_origin, u_inv_spacing, u_lower, u_upper;
uniform float u_value_offset, u_value_scale;
uniform vec2 u_domain;
uniform vec3 u_eye, u_forward, u_right, u_up;
uniform vec2 u_half;
uniform ivec2 u_size;
uniform float u_step, u_threshold;
uniform vec3 u_background;
layout(location = 0) out vec4 out_radiance;
layout(location = 1) out vec4 out_diag;

void main() {
    vec2 ndc = 2.0 * gl_FragCoord.xy / vec2(u_size) - 1.0;
    vec3 d = normalize(u_forward + (ndc.x * u_half.x) * u_right + (ndc.y * u_half.y) * u_up);
    vec3 t0 = (u_lower - u_eye) / d, t1 = (u_upper - u_eye) / d;
    float te = max(max(max(min(t0.x, t1.x), min(t0.y, t1.y)), min(t0.z, t1.z)), 0.0);
    float tx = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), max(t0.z, t1.z));
    int n = tx > te ? int(ceil((tx - te) / u_step)) : 0;
    vec3 scale = u_inv_spacing / vec3(u_shape);
    vec3 p = (u_eye + (te + 0.5 * u_step) * d - u_origin) * scale + 0.5 / vec3(u_shape);
    vec3 dp = u_step * d * scale;
    vec3 L = vec3(0.0);
    float T = 1.0;
    int k = 0;
    for (; k < n && T >= u_threshold; ++k, p += dp) {
        float value = u_value_offset + u_value_scale * texture(u_volume, p).r;
        vec4 o = texture(u_transfer, vec2(((value - u_domain.x) / (u_domain.y - u_domain.x) * 255.0 + 0.5) / 256.0, 0.5));
        float b = exp(-o.x * u_step);
        L += T * (1.0 - b) * o.yzw;
        T *= b;
    }
    out_radiance = vec4(L + T * u_background, T);
    out_diag = vec4(float(k), 0.0, 0.0, float(n));
}
