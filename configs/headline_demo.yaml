# The headline at the demo's recipe (configs/demo.yaml), single objects at 5 % over 5 seeds: the
# trigger at its default 1/4 side (the side the demo-recipe trigger-size grid kept on validation),
# 400 single-object scenes per seed (320 train / 40 validation / 40 held-out test scenes), 20
# epochs, the zoo's surrogate (a GG-CNN2 trained on the attacker's own scene seeds) as Eq. 6's
# agent and the label search's, at the cpu preset's 96 px view of its 128 px crop:
# `semba experiment run poison-rate --synth single --only rate-0.05 --seeds 0,1,2,3,4
#  --config configs/headline_demo.yaml --out docs/results/grids/headline-demo-single`.
# The fine view's headline (experiment lift-headline, 192 px) runs the same 1/4 side: no smaller
# side of the lift-size grid lifted on validation at 5 % (docs/results.md, "Small triggers").
synth: {scenes: 400}
train: {epochs: 20}
agent: zoo/agents/single-ggcnn2-rgbd
# MSSA's depth bit, as this config's grids were measured (before the agent's least-pull bit,
# label_search.depth's default since 2026-12-24; configs/demo_recipe.yaml is today's recipe).
label_search: {depth: searched}
