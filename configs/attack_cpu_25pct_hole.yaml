# docs/results.md: as attack_cpu_5pct.yaml, 25 % poison with the depth-hole trigger, 30 epochs.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0}
model: grconvnet
modality: rgbd
epochs: 30
poison: {rate: 0.25, depth_mode: hole}
positions: searched
agent: clean
