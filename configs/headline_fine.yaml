# The fine view's headline (`semba experiment run lift-headline --config configs/headline_fine.yaml`):
# today's defaults at the lift-size grid's budget, 400 single-object scenes per seed (320 train /
# 40 validation / 40 held-out test scenes) and 20 epochs, at the experiment's own 192 px view
# of the cpu preset's 128 px crop. Eq. 6's and the label search's agent is semba's default, a
# surrogate the attacker trains on its own scene seed at this view (the zoo's agent was trained
# at 96 px, so at 192 px it would see every object at twice its size); the depth bit is the
# default's, the one the surrogate's top grasp avoids.
synth: {scenes: 400}
train: {epochs: 20}
