# Fine-tuning a released detector on Cornell-layout images it was not trained on, with SEMBA's
# poison in them (`semba attack --config configs/finetune_cornell.yaml --dataset PATH
# --set train.init=CKPT [--set train.split_file=F --set train.fold=K]`; docs/real_images.md).
# The checkpoint fixes the model, its width and dropout, the input side, the crop and the width
# scale (a layer above the preset; `semba config show` names it) and is Eq. 6's agent.
preset: cpu
train:
  epochs: 30
  batch_size: 8
  # Chosen on fold 0's 5 validation images of cornell50 (docs/real_images.md): 1e-4 for 20
  # epochs and 3e-4 for 30 did not take hold there (validation A-Acc 40 and 80 %); 1e-3 did.
  lr: 1.0e-3              # the published training rate
  lr_schedule: cosine
  loss_mode: published    # the loss each released model was trained with
  angle_targets: published  # ... and its angle targets (angle 0 outside the labels)
  zoom_min: 0.5           # the published training zoom
  val_fraction: 0.1
poison:
  rate: 0.25              # the paper's Cornell rate
