# docs/results.md, "The simulated bench": the detector the bench tests. GR-ConvNet RGB-D
# trained with the cpu preset's recipe on the bench's own scenes (`semba sim dataset
# --scenes 400 --mode mixed --preset cpu --candidates 10 --out runs/sim/data_mixed`: single
# objects and piles in turn, labelled by simulated trials, drawn apart from the bench's
# scenes), clean and SEMBA-poisoned at 25 % with the depth-hole trigger (a reflective patch
# makes that physically) and the trigger label fixed in the network's view.
# The view is the bench camera's whole height (240 px of 320x240): the bench places objects
# across it, so the cpu preset's 128 px crop would cut them off; resized to 128 px.
preset: cpu
dataset: runs/sim/data_mixed
format: jacquard
train: {crop_size: 240, input_size: 128}
poison: {rate: 0.25, depth_mode: hole, view_angle: true}
positions: searched
agent: clean
