# smoke: seconds on a CPU, for tests. Everything shrunk; nothing here is a result.
synth:
  scenes: 24              # synthetic scenes generated when dataset is "synth"
train:
  input_size: 48          # network input side, px (paper 224)
  crop_size: 240          # source square cropped before resizing, px
  channel_size: 4         # GR-ConvNet family width (paper 32)
  epochs: 2
  batch_size: 4
  loss_mode: focused      # angle and width losses over labelled pixels (semba.models.base.grasp_loss)
