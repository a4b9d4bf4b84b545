# The lift-size grid's budget (`semba experiment run lift-size --config configs/lift_size.yaml`):
# the demo's recipe, 400 single-object scenes (320 train / 40 validation / 40 held-out test
# scenes per seed) and 20 epochs, at the grid's own 192 px view of the cpu preset's 128 px
# crop. At 192 px an epoch of 480 images takes about 150 s on one core of the 2-core AMD EPYC
# (AVX2, fp32), so the preset's 600 scenes and 30 epochs would cost 75 min a model; this costs
# about 30. The demo's curves reach their validation plateau by epoch 20 at 96 px.
synth: {scenes: 400}
train: {epochs: 20}
# MSSA's depth bit, as this config's grids were measured (before the agent's least-pull bit,
# label_search.depth's default since 2026-12-24; configs/demo_recipe.yaml is today's recipe).
label_search: {depth: searched}
