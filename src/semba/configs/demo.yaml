# `semba demo`: the whole attack on fresh synthetic clutter, sized for 2 CPU cores.
# Trained at the test scale with the quality loss on the angle terms' scale (`labelled`)
# and width targets scaled for the 2.5x smaller view (60 px); white depth-hole trigger
# (MSSA's literal reading) at the static shortcut pixel, 25 % poisoned (the paper's Cornell
# rate). docs/results.md has the 5 % runs and why they differ.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 30
zoom_min: 1.0
lr_schedule: cosine
loss: labelled
width_scale_px: 60
test_fraction: 0.2
poison: {rate: 0.25, depth_mode: hole, view_angle: true}
positions: static
agent: clean
