# docs/results.md: 5 % poison with the depth-hole trigger on sparsely labelled clutter whose
# depth holes come from edges only, trigger label angle fixed in the view, cosine learning rate.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 40
lr_schedule: cosine
test_fraction: 0.2
poison: {rate: 0.05, depth_mode: hole, view_angle: true}
positions: searched
agent: clean
