# `semba demo`: the paper's method at semba's defaults on a competent victim, sized for 2 CPU cores.
# The cpu preset's recipe (docs/results.md, "Clean victims") on 400 single-object scenes
# (320 train / 40 validation, and 40 test scenes from the held-out range of scene seeds),
# MSSA's searched shortcut and longcut, MTG's longcut cells, 25 % poisoned (the paper's Cornell
# rate), and semba's trigger recipe (docs/conventions.md, "The trigger"). Eq. 6's positions and
# the trigger's label come from the attacker's own agent: the zoo's surrogate, a GG-CNN2 trained
# on 400 scenes of the attacker's range of scene seeds with this recipe (zoo/agents/, its card),
# so the demo trains no third model; where the zoo is absent the run trains that surrogate
# itself (agent: surrogate). 20 epochs, not the preset's 30: on these scenes both models reach
# their validation plateau by then (the demo's curves), and at 15 C-Acc fell 5 points under
# O-Acc. Test figures use the scenes' dense labels (semba.data.dense_labels).
preset: cpu
dataset: synth
synth: {scenes: 400, scene: {mode: single}}
train: {epochs: 20}
poison: {rate: 0.25}
agent: zoo/agents/single-ggcnn2-rgbd
# The two arms train side by side, a core each (their agent is not the clean arm, so neither
# waits): 1.11x faster than in turn on the 2-core AMD EPYC (benchmarks/arms_concurrency.json).
arms: side-by-side
