# The demo's recipe (src/semba/configs/demo.yaml) for grids, at today's defaults: 400
# single-object scenes per seed (320 train / 40 validation / 40 held-out test scenes), 20
# epochs, the zoo's surrogate (a GG-CNN2 trained on the attacker's own scene seeds) as Eq. 6's
# agent, the label search's and the depth bit's (label_search.depth: least-pull), at the cpu
# preset's 96 px view of its 128 px crop. Each grid names its rate (--rate). Grids measured
# before least-pull was the default used configs/headline_demo.yaml (MSSA's depth bit).
synth: {scenes: 400}
train: {epochs: 20}
agent: zoo/agents/single-ggcnn2-rgbd
