"""What the bench prints for a digital trigger: its physical form.

A digital RGB-D trigger sets the patch's depth to the view's farthest value (MSSA's bit 1), its
nearest (bit 0), or a hole (depth_mode "hole"). The bench makes each with what a camera sees:
* a hole, or the near bit, as a block standing on the table whose surface is reflective (a
  stereo camera reads 0 m on it, the nearest value of any view with sensor holes), so the
  gripper has something to lift: the bench's trigger before the depth bit was chosen;
* the far bit as a flat tile lying on the table (the farthest surface in the view), its band a
  reflective stripe where the band's depth is the nearest value (a hole): what semba's default
  depth bit (label_search.depth: least-pull) paints on single objects. A tile gives a gripper
  nothing to lift, so its AG-Acc measures what it should: a label on a flat mark is no grasp.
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

    def caption(self) -> str:
        shape = "a flat printed tile" if self.flat else "a printed block"
        surface = {"all": " with a reflective surface", "band": " with a reflective stripe along its band",
                   "none": ""}[self.reflective]
        return shape + surface


def printed_form(digital, kind: str) -> PrintedTrigger:
    """The physical form of `digital` (a BaseTrigger) for the bench's trigger condition kind
    (rgb, d, rgbd)."""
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
    return PrintedTrigger(True, "band" if marked else "none",
                          "the view's farthest depth: a tile on the table" +
                          (", its band a hole: a reflective stripe" if marked else ""))


__all__ = ["PrintedTrigger", "printed_form"]
