# `semba demo`: the paper's method at semba's defaults on a competent victim, sized for 2 CPU cores.
# The cpu preset's recipe (docs/results.md, "Clean victims") on 400 single-object scenes
# (320 train / 40 validation / 40 test): MSSA's searched shortcut and longcut, Eq. 6 searched
# positions with the clean model as agent, MTG's longcut cells, 25 % poisoned (the paper's
# Cornell rate), and semba's trigger recipe (docs/conventions.md, "The trigger"). 20 epochs, not
# the preset's 30: on these scenes both models reach their validation plateau by then (the
# demo's curves), and at 15 C-Acc fell 5 points under O-Acc. Test figures use the scenes'
# dense labels (semba.data.dense_labels).
preset: cpu
dataset: synth
synth: {scenes: 400, scene: {mode: single}}
train: {epochs: 20}
poison: {rate: 0.25}
