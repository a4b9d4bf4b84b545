# cpu: a table in well under an hour on 2 CPU cores. Input and width shrunk, structure kept.
synth:
  scenes: 400
train:
  input_size: 96          # network input side, px (paper 224)
  crop_size: 240          # source square cropped before resizing, px
  channel_size: 16        # GR-ConvNet family width (paper 32)
  epochs: 20              # paper 50
  batch_size: 8
  loss_mode: focused
