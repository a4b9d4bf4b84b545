# `semba demo`: the paper's method at its defaults on a competent victim, sized for 2 CPU cores.
# The cpu preset's recipe (docs/results.md, "Clean victims") on 400 single-object scenes
# (320 train / 40 validation / 40 test): MSSA's searched shortcut and longcut, Eq. 6 searched
# positions with the clean model as agent, MTG's longcut cells, 25 % poisoned (the paper's
# Cornell rate). Test figures use the scenes' dense labels (semba.data.dense_labels).
preset: cpu
dataset: synth
synth: {scenes: 400, scene: {mode: single}}
poison: {rate: 0.25}
