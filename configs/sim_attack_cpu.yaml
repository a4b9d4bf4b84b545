# docs/results.md: the detector the simulated bench tests. GR-ConvNet RGB-D trained on the
# bench's own scenes (semba sim dataset --scenes 80 --mode clutter --preset cpu), clean and
# SEMBA-poisoned at 25 % with the depth-hole trigger (a reflective patch makes that physically).
preset: cpu
dataset: runs/sim/data_clutter
format: jacquard
model: grconvnet
modality: rgbd
epochs: 40
lr_schedule: cosine
test_fraction: 0.2
poison: {rate: 0.25, depth_mode: hole, view_angle: true}
positions: searched
agent: clean
