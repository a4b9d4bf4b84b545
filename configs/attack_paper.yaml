# The paper's settings (a GPU): 224 px, channel size 32, 50 epochs, batch 8.
preset: paper
dataset: synth
synth: {mode: clutter, scenes: 2000, seed: 0}
model: grconvnet
modality: rgbd
poison: {rate: 0.05}
positions: searched
