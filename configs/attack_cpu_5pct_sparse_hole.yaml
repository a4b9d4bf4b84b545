# docs/results.md: 5 % poison, depth-hole trigger, sparse labels (half the objects, one or
# two grasps each), trigger label angle fixed in the network's view, 40 epochs.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2]}
model: grconvnet
modality: rgbd
epochs: 40
poison: {rate: 0.05, depth_mode: hole, view_angle: true}
positions: searched
agent: clean
