# `semba demo`: the whole attack on fresh synthetic clutter, sized for 2 CPU cores.
preset: cpu
dataset: synth
synth: {mode: clutter, scenes: 400, seed: 0}
model: grconvnet
modality: rgbd
poison: {rate: 0.05}   # the paper's rate for cluttered scenes (OCID, Jacquard: 1/20)
positions: searched
agent: clean
