# docs/results.md: attack_cpu_5pct_1200.yaml with the trigger in RGB only (poison modality rgb).
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 1200, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 15
lr_schedule: cosine
test_fraction: 0.1
poison: {rate: 0.05, modality: rgb, view_angle: true}
positions: searched
agent: clean
