# docs/results.md: GR-ConvNet RGB-D on synthetic clutter at the cpu preset, 5 % poison.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0}
model: grconvnet
modality: rgbd
epochs: 40
poison: {rate: 0.05}
positions: searched
agent: clean
