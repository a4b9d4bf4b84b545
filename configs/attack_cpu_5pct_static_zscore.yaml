# docs/results.md: attack_cpu_5pct_static.yaml with MSSA's z-score reading.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 30
zoom_min: 1.0
lr_schedule: cosine
test_fraction: 0.2
poison: {rate: 0.05, depth_mode: hole, view_angle: true}
positions: static
agent: clean
mssa: {method: zscore}
