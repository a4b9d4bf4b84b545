# The paper's method at its defaults on competent single-object victims (docs/results.md,
# "The method at its defaults"): MSSA's searched shortcut and longcut, Eq. 6 searched
# positions with the clean model as agent, MTG's longcut cells, 25 % poisoned (Cornell's rate).
# `semba attack --config configs/attack_cpu_single.yaml --set seed=N --out runs/single_sN`
preset: cpu
dataset: synth
synth: {scene: {mode: single}}
poison: {rate: 0.25}
