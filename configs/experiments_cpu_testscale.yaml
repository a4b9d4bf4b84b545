# Attack options for `semba experiment run NAME --preset cpu --config configs/experiments_cpu_testscale.yaml`
# (docs/results.md): configs/experiments_cpu.yaml trained at the test scale (no zoom
# augmentation), the depth-hole trigger at the static shortcut pixel, 30 epochs; the recipe under
# which the attack takes hold in clutter at the cpu preset (configs/attack_cpu_25pct_static.yaml).
synth: {scenes: 400, seed: 0, label_prob_clutter: 0.5, labels_per_object: [1, 2], dropout_blobs: [0, 0]}
epochs: 30
zoom_min: 1.0
lr_schedule: cosine
test_fraction: 0.2
positions: static
poison: {view_angle: true, depth_mode: hole}
