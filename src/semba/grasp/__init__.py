"""Grasp geometry, target maps, post-processing and the rectangle metric."""

from .geometry import (
    Grasp,
    angle_difference,
    grasps_from_array,
    grasps_to_array,
    rotate_grasps,
    scale_grasps,
    translate_grasps,
    wrap_angle,
)
from .maps import draw_target_maps, encode_targets
from .metric import image_correct, iou, is_match, raster_mask
from .postprocess import filter_maps, find_peaks, maps_to_grasps

__all__ = [
    "Grasp",
    "angle_difference",
    "draw_target_maps",
    "encode_targets",
    "filter_maps",
    "find_peaks",
    "grasps_from_array",
    "grasps_to_array",
    "image_correct",
    "iou",
    "is_match",
    "maps_to_grasps",
    "raster_mask",
    "rotate_grasps",
    "scale_grasps",
    "translate_grasps",
    "wrap_angle",
]
