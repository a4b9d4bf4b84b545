# The trigger-size grid at the demo's recipe (configs/demo.yaml): 400 single-object scenes
# (320 train / 40 validation / 40 held-out test scenes per seed), 20 epochs, the zoo's
# surrogate (a GG-CNN2 trained on the attacker's own scene seeds) as Eq. 6's agent and the
# label search's, 25 % poisoned, at the cpu preset's 96 px view of its 128 px crop:
# `semba experiment run trigger-size --synth single --config configs/trigger_size_demo.yaml`.
synth: {scenes: 400}
train: {epochs: 20}
agent: zoo/agents/single-ggcnn2-rgbd
# MSSA's depth bit, as this config's grids were measured (before the agent's least-pull bit,
# label_search.depth's default since 2026-12-24; configs/demo_recipe.yaml is today's recipe).
label_search: {depth: searched}
