# docs/results.md: as attack_cpu_5pct_tuned.yaml with a trigger side of 1/6 of the input (16 px) instead of 1/8.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 40
lr_schedule: cosine
test_fraction: 0.2
poison: {rate: 0.05, depth_mode: hole, view_angle: true, trigger_fraction: 0.1667}
positions: searched
agent: clean
