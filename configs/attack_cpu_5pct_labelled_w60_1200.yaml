# docs/results.md: the demo's configuration (configs/demo.yaml) with 1,200 scenes at 5 %.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 1200, seed: 0, dropout_blobs: [0, 0]}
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
