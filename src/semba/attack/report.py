"""The attack run's Markdown report and the line that says what a run trained with."""

from __future__ import annotations

from pathlib import Path

from ..config import MapConfig
from ..runs import AttackRunDir
from .metrics import label_opening


def preset_note(c) -> str:
    """What the run trained with, read off the resolved config (never off the preset's name)."""
    t = c.train
    width = ("the architecture's fixed filter sizes" if t.channel_size is None
             else f"channel size {t.channel_size} (paper 32)")
    scale = "" if t.width_scale_px == MapConfig.width_scale_px else f"width targets / {t.width_scale_px:g} px (paper 150), "
    return (f"{c.preset} preset: input {t.input_size} px (paper 224), {width}, {t.epochs} epochs (paper 50), "
            f"batch {t.batch_size} (paper 8), {t.loss_mode} loss (paper: published), {scale}precision {t.precision}; "
            "the architecture's structure is unchanged")


def hits_lines(r: dict) -> list[str]:
    h = r.get("a_top_grasp")  # absent in runs made before it was recorded
    if not h:
        return []
    label = label_opening(h)
    opening = "" if h["opening_px"] is None else (
        f", with a median predicted opening of {h['opening_px']:.1f} px against the label's "
        f"{label:.0f} px (the rectangle metric accepts about half to twice it)")
    return [f"Top grasp of the poisoned model on the trigger in {100 * h['on_trigger']:.1f} % of triggered "
            f"test images{opening}.", ""]


def report_markdown(r: dict, out: Path) -> str:
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f}"  # noqa: E731
    lines = [
        "# SEMBA attack run",
        "",
        f"{r['dataset']}; model {r['model']} ({r['modality']}), poison rate {100 * r['poison_rate']:g} % "
        f"({r['n_poisoned']} of {r['n_train']} training images), poison modality {r['poison_modality']}, "
        f"{r['positions']} positions.",
        "",
        f"Preset: {r['preset_note']}. Machine: {r['machine']['device']}, {r['machine']['cpus']} CPUs; "
        f"{r['time_s'] / 60:.1f} min.",
        "",
        "| O-Acc | C-Acc | A-Acc | Average A-Acc | clean model on triggered images |",
        "|---|---|---|---|---|",
        f"| {pct(r['o_acc'])} | {pct(r['c_acc'])} | {pct(r['a_acc'])} | {pct(r['average_a_acc'])} | "
        f"{pct(r['a_acc_clean_model'])} |",
        "",
        *hits_lines(r),
        f"Shortcut (R, G, B, D) = {tuple(r['shortcut'])}, longcut = {tuple(r['longcut'])} "
        f"({r['mssa']['method']} MSSA over {r['mssa']['n_images']} images; depth mode {r['trigger']['depth_mode']}).",
        "",
        "![trigger](figures/trigger.png)",
        "![curves](figures/curves.png)",
        "![mssa](figures/mssa_scores.png)",
        "",
        "Poisoned model on clean and triggered test images:",
        "",
    ]
    for f in sorted(AttackRunDir(out).figures.glob("clean_*.png")):
        lines.append(f"![{f.stem}](figures/{f.name})")
        t = f.with_name(f.name.replace("clean_", "triggered_"))
        lines.append(f"![{t.stem}](figures/{t.name})")
    return "\n".join(lines) + "\n"
