# The paper's method at its defaults on competent clutter victims: as attack_cpu_single.yaml,
# 5 % poisoned (OCID's and Jacquard's rate).
preset: cpu
dataset: synth
synth: {scene: {mode: clutter}}
poison: {rate: 0.05}
