# The victim's own fine-tuning recipe for a released detector on Cornell-layout images, chosen
# as a victim would: on the clean arm's validation O-Acc, never on the attack. On fold 0's 5
# validation images of cornell50 (docs/real_images.md, "The recipe"), 1e-4 for 20 epochs kept
# the released GR-ConvNet at 100 % where 3e-4 for 30 gave 60 % and 1e-3 for 30 (the recipe
# configs/finetune_cornell.yaml was chosen by, the attack's validation A-Acc) 80 %.
# `semba experiment run real-images --dataset ../shared/data/cornell50 --config
#  configs/finetune_cornell_victim.yaml --init runs/published/grconvnet-rgbd --only
#  grconvnet-rgbd-rate-0.25 --out docs/results/grids/real-images-cornell50-victim`.
preset: cpu
train:
  epochs: 20
  batch_size: 8
  lr: 1.0e-4
  lr_schedule: cosine
  loss_mode: published    # the loss each released model was trained with
  angle_targets: published  # ... and its angle targets (angle 0 outside the labels)
  zoom_min: 0.5           # the published training zoom
  val_fraction: 0.1
poison:
  rate: 0.25              # the paper's Cornell rate
