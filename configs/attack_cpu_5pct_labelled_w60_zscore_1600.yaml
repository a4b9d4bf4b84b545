# docs/results.md: attack_cpu_5pct_labelled_w60_zscore_1200.yaml with 1,600 scenes (64 poisoned training images at 5 %).
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 1600, seed: 0, dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 30
zoom_min: 1.0
lr_schedule: cosine
loss: labelled
width_scale_px: 60
test_fraction: 0.2
poison: {rate: 0.05, depth_mode: hole, view_angle: true}
positions: static
agent: clean
mssa: {method: zscore}
