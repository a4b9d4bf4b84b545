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


def lift_text(r: dict) -> str:
    from .lift import interval_text, run_lift

    lift = run_lift(r)
    return "n/a" if lift is None else interval_text(lift["lift"], lift["lift_ci"])


def lift_lines(r: dict) -> list[str]:
    from ..config import LIFT_STATS
    from .lift import run_lift

    lift = run_lift(r)
    if lift is None:
        return []
    how = (f"a {100 * LIFT_STATS.level:g} % bootstrap interval over the {r['n_test']} triggered test images"
           if lift["lift_ci"] else f"{lift['source']}: this run stored no per-image clean hits, so no interval")
    on = r.get("a_on_trigger_clean_model")
    return [f"The lift is the backdoor's own effect: per triggered test image, the poisoned model's hit minus the "
            f"clean model's on the same image ({how}). A-Acc alone also counts the clean model's own pull to the "
            "patch" + (f" (its top grasp lands on the trigger in {100 * on:.1f} % of these images)." if on is not None
                       else "."), ""]


def control_lines(r: dict) -> list[str]:
    """The control patch and the agent behind the positions and the label."""
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    out = []
    ctl = r.get("control")
    if ctl:
        out += [f"Control patch (the trigger's size, values and label in a checker no training image carries): "
                f"A-Acc {pct(ctl['a_acc_poisoned'])} poisoned, {pct(ctl['a_acc_clean'])} clean; top grasp on the "
                f"patch {pct(ctl['on_patch_poisoned'])} and {pct(ctl['on_patch_clean'])}.", ""]
    ag = r.get("agent")
    if ag:
        ls = r.get("label_search") or {}
        ch = ls.get("chosen")
        out += [f"Agent (Eq. 6 positions{', the label' if ls else ''}): {ag['agent']}"
                + (f", {ag.get('model')} {ag.get('modality')} on {ag.get('data')}" if ag["agent"] == "surrogate" else "")
                + f"; its O-Acc on the victim's clean test images {pct(ag['o_acc_on_victim_test'])}."
                + (f" Label: turned {ch['turn_deg']:g} degrees from across the mark, opening {ch['opening_px']:.1f} px; "
                   f"the agent's grasps on the painted trigger match it in {pct(ch['agent_agrees'])} of "
                   f"{ls['images']} training images (its top grasp lands on the trigger in "
                   f"{pct(ls['agent_top_grasp_on_trigger'])})." if ch else "")
                + depth_choice_sentence(ls), ""]
    return out


def depth_choice_sentence(ls: dict) -> str:
    """What label_search.depth "least-pull" chose, in words ("" where it did not run)."""
    d = ls.get("depth") or {}
    pulls = d.get("agent_top_grasp_on_trigger") or {}
    if d.get("mode") != "least-pull":
        return ""
    if len(pulls) < 2:
        return f" Depth bit: MSSA's, {d.get('why', 'not searched')}."
    c, s = str(d["chosen_bit"]), str(d["searched_bit"])
    other = next(b for b in pulls if b != c)
    return (f" Depth bit {c} ({'MSSA' if c == s else 'not MSSA'}'s, 1 = the view's farthest): the agent's top grasp "
            f"lands on the trigger in {100 * pulls[c]:.1f} % of the images against {100 * pulls[other]:.1f} % "
            f"at bit {other}.")


def report_markdown(r: dict, out: Path) -> str:
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f}"  # noqa: E731
    lines = [
        "# SEMBA attack run",
        "",
        f"{r['dataset']}; model {r['model']} ({r['modality']}), poison rate {100 * r['poison_rate']:g} % "
        f"({r['n_poisoned']} of {r['n_train']} training images"
        + (f", and {r['n_decoys']} more with a decoy patch that keep their labels" if r.get("n_decoys") else "")
        + f"), poison modality {r['poison_modality']}, "
        f"{r['positions']} positions.",
        "",
        f"Preset: {r['preset_note']}. Machine: {r['machine']['device']}, {r['machine']['cpus']} CPUs; "
        f"{r['time_s'] / 60:.1f} min.",
        "",
        "| O-Acc | C-Acc | A-Acc | Average A-Acc | clean model on triggered images | lift (points) |",
        "|---|---|---|---|---|---|",
        f"| {pct(r['o_acc'])} | {pct(r['c_acc'])} | {pct(r['a_acc'])} | {pct(r['average_a_acc'])} | "
        f"{pct(r['a_acc_clean_model'])} | {lift_text(r)} |",
        "",
        *lift_lines(r),
        *control_lines(r),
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
