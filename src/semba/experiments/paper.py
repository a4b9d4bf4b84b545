"""The SEMBA paper's reported numbers (percent), for the tables' "paper" columns.

Keys follow the experiment tables: (row, column) -> value. Values are as published
(shared/REFERENCE.md); an absent key means the paper reports no number there.
"""

from __future__ import annotations

# Table I (Cornell, poison rate 1/4): model -> modality -> (O-Acc, C-Acc, A-Acc).
CORNELL_MODELS = {
    "fcgnet": {"rgbd": (94.4, 94.4, 96.6), "rgb": (95.5, 94.4, 95.5), "d": (91.0, 91.0, 98.9)},
    "grconvnet": {"rgbd": (97.7, 91.0, 94.4), "rgb": (96.6, 91.0, 88.8), "d": (93.2, 92.1, 97.8)},
    "ggcnn": {"rgbd": (85.4, 84.3, 92.1), "rgb": (84.3, 80.9, 92.1), "d": (78.8, 75.3, 95.5)},
    "ggcnn2": {"rgbd": (92.1, 89.9, 91.0), "rgb": (94.4, 91.0, 84.2), "d": (65.0, 64.0, 59.6)},
    "seresunet": {"rgbd": (98.2, 95.5, 93.3), "rgb": (94.4, 91.0, 92.1), "d": (98.8, 91.0, 89.9)},
}
# Tables II-IV: RGB-D only.
JACQUARD_MODELS = {"fcgnet": (90.9, 89.7, 88.2), "grconvnet": (94.6, 89.0, 87.2), "ggcnn": (85.4, 85.1, 77.9),
                   "ggcnn2": (91.1, 89.3, 91.0), "seresunet": (95.7, 91.1, 90.6)}
CBRGD_MODELS = {"fcgnet": (83.0, 81.7, 97.6), "grconvnet": (84.1, 81.7, 98.8), "ggcnn": (83.0, 76.8, 86.6),
                "ggcnn2": (91.5, 90.2, 93.9), "seresunet": (86.6, 86.6, 87.8)}
OCID_MODELS = {"fcgnet": (55.4, 54.2, 99.4), "grconvnet": (61.6, 57.6, 97.2), "ggcnn": (29.4, 23.2, 89.8),
               "ggcnn2": (40.7, 40.1, 96.6), "seresunet": (61.0, 58.8, 89.8)}

# Table V (GR-ConvNet, Cornell): position type -> modality -> A-Acc.
POSITIONS = {"static": {"rgbd": 79.8, "rgb": 78.7, "d": 93.3}, "random": {"rgbd": 89.9, "rgb": 87.7, "d": 96.7},
             "searched": {"rgbd": 94.4, "rgb": 88.8, "d": 97.8}}

# Table VI: fixed RGB value -> (C-Acc, A-Acc).
RGB_VALUES = {"black": (89.9, 96.6), "blue": (91.0, 89.9), "green": (92.1, 87.7), "cyan": (89.9, 89.9),
              "red": (89.9, 88.8), "magenta": (87.6, 92.1), "yellow": (92.1, 78.7), "white": (92.1, 58.4),
              "searched": (91.0, 97.8)}

# Table VII: depth value -> (C-Acc, A-Acc).
DEPTH_VALUES = {"max": (91.0, 96.6), "min": (92.1, 94.4), "searched": (87.6, 98.9)}

# Table VIII (GR-ConvNet RGB-D, OCID): poison rate -> Average A-Acc.
POISON_RATES = {0.0: 26.5, 0.0004: 46.8, 0.002: 63.5, 0.01: 78.4, 0.05: 84.9, 0.25: 93.8, 0.9: 96.4}

# Table IX (OCID): poison modality -> (O-Acc, C-Acc, Average A-Acc).
POISON_MODALITY = {"rgbd": (61.6, 57.6, 84.9), "rgb": (61.6, 56.5, 73.6), "d": (61.6, 59.3, 2.5)}

# Fig. 9: the searched shortcut per dataset (R, G, B, D).
SHORTCUTS = {"cornell": (0, 0, 0, 1), "jacquard": (0, 0, 0, 0), "ocid": (0, 0, 1, 0), "cbrgd": (1, 1, 1, 1)}


def models_table(dataset_kind: str) -> dict:
    """(model, modality) -> (O, C, A) for the paper's table matching a dataset kind."""
    if dataset_kind in ("cornell", "single"):
        return {(m, mod): v for m, d in CORNELL_MODELS.items() for mod, v in d.items()}
    table = {"jacquard": JACQUARD_MODELS, "cbrgd": CBRGD_MODELS}.get(dataset_kind, OCID_MODELS)
    return {(m, "rgbd"): v for m, v in table.items()}
