# docs/results.md: as the demo (5 %, 20 epochs), with the trigger label kept at angle 0 in the
# network's view under training turns (PoisonConfig.view_angle).
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0}
model: grconvnet
modality: rgbd
poison: {rate: 0.05, view_angle: true}
positions: searched
agent: clean
