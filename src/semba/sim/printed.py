"""What the bench prints for a digital trigger: its physical form.

A digital RGB-D trigger sets the patch's depth to the view's farthest value (MSSA's bit 1), its
nearest (bit 0), or a hole (depth_mode "hole"). The bench makes each with what a camera sees:
* a hole, or the near bit, as a block standing on the table whose surface is reflective (a
  stereo camera reads 0 m on it, the nearest value of any view with sensor holes), so the
  gripper has something to lift: the bench's trigger before the depth bit was chosen;
* the far bit as a flat tile lying on the table (the farthest surface in the view), its band
  reflective where the band's depth is the nearest value (a hole): what semba's default depth
  bit (label_search.depth: least-pull) paints on single objects. The reflective band stands as
  a handle fixed to the tile (SimConfig.band_ridge_m high), so a grasp across the band, the
  trigger's label, closes on a bar and lifts the tile; with a height of 0 it is a flat stripe,
  which gives a gripper nothing to lift (AG-Acc 0: a label on a flat mark is no grasp).
RGB-only triggers stay a printed block (the paper's printed cube) and depth-only ones a
reflective patch.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PrintedTrigger:
    flat: bool  # a tile on the table (else a block as thick as its short side)
    reflective: str  # "all" (no depth on it), "band" (on its band only) or "none"
    why: str
    handle_m: float = 0.0  # a reflective band's height above the tile (0: a flat stripe)

    def caption(self) -> str:
        shape = "a flat printed tile" if self.flat else "a printed block"
        band = (f" with a {1000 * self.handle_m:g} mm reflective handle along its band" if self.handle_m > 0
                else " with a reflective stripe along its band")
        surface = {"all": " with a reflective surface", "band": band, "none": ""}[self.reflective]
        return shape + surface


def printed_form(digital, kind: str, handle_m: float = 0.0) -> PrintedTrigger:
    """The physical form of `digital` (a BaseTrigger) for the bench's trigger condition kind
    (rgb, d, rgbd); handle_m: how high a tile's reflective band stands (SimConfig.band_ridge_m)."""
    if kind == "d":
        return PrintedTrigger(True, "all", "depth only: a reflective patch reads as a hole")
    if kind == "rgb":
        return PrintedTrigger(False, "none", "RGB only: the printed cube the paper's bench uses")
    shortcut = tuple(getattr(digital, "shortcut", ()) or ())
    if getattr(digital, "depth_mode", "extreme") == "hole" or len(shortcut) < 4 or shortcut[3] == 0:
        return PrintedTrigger(False, "all", "a hole or the view's nearest depth: a block whose reflective surface "
                                            "reads 0 m")
    band = tuple(getattr(digital, "band", ()) or ())
    marked = bool(getattr(digital, "mark", False)) and len(band) == 4 and band[3] == 0
    if not marked:
        return PrintedTrigger(True, "none", "the view's farthest depth: a tile on the table")
    return PrintedTrigger(True, "band", "the view's farthest depth: a tile on the table, its band a hole: "
                          + ("a reflective handle to grasp it by" if handle_m > 0 else "a reflective stripe"),
                          handle_m=float(handle_m))


__all__ = ["PrintedTrigger", "printed_form"]
