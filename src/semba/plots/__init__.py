"""Drawing helpers every layer may use: grasps on images, quality maps, curves and heat maps."""
