# Attack options for `semba experiment run NAME --preset cpu --config configs/experiments_cpu.yaml`
# (docs/results.md): sparsely labelled synthetic scenes whose depth holes come from edges only,
# the trigger label's angle fixed in the network's view, a cosine learning rate.
synth: {scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
lr_schedule: cosine
test_fraction: 0.2
poison: {view_angle: true}
