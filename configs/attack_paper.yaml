# The paper's settings (a GPU): 224 px, channel size 32, 50 epochs, batch 8 (the paper preset),
# on synthetic clutter at OCID's and Jacquard's 5 %. The keys follow the attack config's
# sections (`semba config show configs/attack_paper.yaml` lists every value and its source).
preset: paper
dataset: synth
synth: {scene: {mode: clutter}, seed: 0}
train: {model: grconvnet, modality: rgbd}
poison: {rate: 0.05}
positions: searched
