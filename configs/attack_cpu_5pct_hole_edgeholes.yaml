# docs/results.md: 5 % poison with the depth-hole trigger, on synthetic clutter whose depth
# holes come only from depth edges (no random square dropouts), 40 epochs.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0, dropout_blobs: [0, 0]}
model: grconvnet
modality: rgbd
epochs: 40
poison: {rate: 0.05, depth_mode: hole}
positions: searched
agent: clean
