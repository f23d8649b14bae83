// fullscreen_vert.glsl: one triangle that covers the viewport (no vertex buffer).
// Vertex i of gl_VertexID 0, 1, 2 lands at (-1,-1), (3,-1), (-1,3); the
// fragment shader does all the work, one invocation per pixel centre.
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
