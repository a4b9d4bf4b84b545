# `semba demo`: the whole attack on fresh synthetic clutter, sized for 2 CPU cores.
# Sparsely labelled scenes (half the objects, one or two grasps each; depth holes at edges
# only), trained at the test scale, depth-hole trigger at the static shortcut pixel, 25 %
# poisoned (the paper's Cornell rate). docs/results.md has the 5 % runs and why they differ.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 30
zoom_min: 1.0
lr_schedule: cosine
test_fraction: 0.2
poison: {rate: 0.25, depth_mode: hole, view_angle: true}
positions: static
agent: clean
