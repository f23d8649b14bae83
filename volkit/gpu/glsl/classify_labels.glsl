// Slot "classify", label-volume variant: the label whose reconstructed indicator is largest.
//
// Same contract as classify_post.glsl. u_labels is an RGBA float32 texture of
// the indicators of labels 0 .. 3 (channel k is 1 on the nodes of label k and 0
// elsewhere; unused channels 0), volkit.labels.indicator_volume. They are
// reconstructed with the "reconstruct" slot; the largest weight picks the label
// (ties go to the lower label, as numpy's argmax does), and the transfer function
// is read at that integer (TransferFunction.labels: a plateau per label).
// value is the chosen label.
// CPU twin: volkit.labels.Labels (sigma = 0).
uniform sampler3D u_labels;

void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv) {
    vec4 w = reconstruct(u_labels, g);
    int best = 0;
    float top = w.x;
    if (w.y > top) { best = 1; top = w.y; }
    if (w.z > top) { best = 2; top = w.z; }
    if (w.w > top) { best = 3; }
    value = float(best);
    vec4 o = transfer(value);
    sigma_t = o.x;
    Lv = o.yzw;
}
