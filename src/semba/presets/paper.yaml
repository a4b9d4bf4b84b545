# paper: the paper's settings, for a GPU: 224 px input, channel size 32, 50 epochs, batch 8.
synth:
  scenes: 2000
train:
  input_size: 224
  crop_size: 320
  channel_size: 32
  epochs: 50
  batch_size: 8
  loss_mode: published    # the published per-model loss
