# cpu: competent victims on 2 CPU cores. GR-ConvNet RGB-D at these settings reaches the
# paper's Cornell level on single objects in about 6 minutes (docs/results.md, "Clean victims").
# Input shrunk to 96 px and width to 16 channels; the view is a 128 px centre crop resized to
# 96 (single objects fill it as Cornell's do a 224 px crop); the model trains at that one
# scale (zoom_min 1.0) with the quality term on the angle terms' scale (loss labelled),
# width targets over 60 px (the view's widest label) and a cosine learning rate.
synth:
  scenes: 600             # 480 train / 60 validation / 60 test
train:
  input_size: 96          # network input side, px (paper 224)
  crop_size: 128          # source square cropped before resizing, px
  channel_size: 16        # GR-ConvNet family width (paper 32)
  epochs: 30              # paper 50
  batch_size: 8
  loss_mode: labelled
  width_scale_px: 60
  zoom_min: 1.0
  lr_schedule: cosine
