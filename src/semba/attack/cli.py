"""CLI commands of the attack: mssa, poison, attack, demo."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..cli_common import dataset_option, json_option, layout_option, out_option, quiet_option
from ..config import ConfigError, InputConfig
from ..data.sample import FORMAT_HELP


def cmd_mssa(a):
    from ..data import open_dataset
    from .mssa import mssa
    from .pipeline import save_mssa

    ds = open_dataset(a.dataset, a.format)
    res = mssa(ds, None, InputConfig(input_size=a.input_size, crop_size=a.crop_size), a.method, a.sample, a.seed,
               progress=not (a.json or a.quiet))
    out = res.to_dict()
    if a.out:
        save_mssa(res, Path(a.out))
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"shortcut (R, G, B, D) = {tuple(res.shortcut)} at pixel {res.shortcut_pixel}, raw {out['shortcut_raw']}")
        print(f"longcut  (R, G, B, D) = {tuple(res.longcut)} at pixel {res.longcut_pixel}, raw {out['longcut_raw']}")
        print(f"{res.method} scores over {res.n_images} images" + (f"; figure and JSON in {a.out}" if a.out else ""))


def cmd_poison(a):
    from ..data import open_dataset
    from ..data.splits import split_indices
    from ..settings import deep_merge, from_mapping, options_of, parse_assignments
    from .config import AttackConfig
    from .mssa import mssa
    from .poison import PoisonConfig, poison_dataset, write_poisoned
    from .positions import PositionContext, check_mode, place

    # With no agent, the choices that need one fall back to what runs without it, said aloud.
    if a.positions is None:
        a.positions = AttackConfig.positions if a.agent else "random"
    check_mode(a.positions)
    if not a.agent and (a.positions, a.label) == ("random", None):
        print("[semba poison] no --agent: random positions and the label fixed across the mark "
              "(pass --agent CKPT, a detector you own, for Eq. 6 positions and a searched label)")
    ds = open_dataset(a.dataset, a.format)
    icfg = InputConfig(input_size=a.input_size, crop_size=a.crop_size)
    extra = parse_assignments(a.set)
    if set(extra) - {"poison"}:
        raise ConfigError(f"semba poison takes --set poison.KEY=VALUE only, got {sorted(set(extra) - {'poison'})}")
    chosen = {**options_of(a, PoisonConfig), "label": a.label or ("searched" if a.agent else "fixed")}
    pc = from_mapping(PoisonConfig, deep_merge(chosen, extra.get("poison", {})), "poison")
    # What needs an agent, refused before MSSA reads the whole dataset.
    if not a.agent and (a.positions == "searched" or pc.label == "searched"):
        needs = " and ".join(w for w, on in (("--positions searched", a.positions == "searched"),
                                             ("--label searched", pc.label == "searched")) if on)
        raise ConfigError(f"{needs} need(s) --agent CKPT (a detector the attacker owns); or pass --positions "
                          "random and --label fixed")
    train_idx = list(range(len(ds))) if a.split == "all" else split_indices(ds, 0.1, a.seed)[0]
    res = mssa(ds, train_idx, icfg, sample=a.mssa_sample, seed=a.seed)
    trig = pc.make_trigger(res.shortcut, res.longcut)

    def agent():
        from ..inference import Predictor

        p = Predictor.from_checkpoint(a.agent)
        p.input_cfg = icfg
        return p

    if pc.label == "searched":
        from .config import LabelSearch
        from .label_search import apply_label, search_label
        from .report import depth_choice_sentence

        ag = agent()
        found = search_label(ag, ds, train_idx, trig, pc, icfg, LabelSearch(depth=a.label_depth),
                             ag.map_cfg.width_scale_px, pc.seed)
        trig = apply_label(trig, found)
        said = depth_choice_sentence(found)
        if said:
            print(said.strip())

    ctx = PositionContext(ds, pc.side(a.input_size), a.input_size, a.seed, res.shortcut_pixel, agent)
    pds, m = poison_dataset(ds, train_idx, trig, None, pc, icfg, position_fn=lambda chosen: place(a.positions, ctx, chosen),
                            zoom_min=a.zoom_min)
    write_poisoned(pds, a.out, a.layout)
    decoys = f", {len(m.decoys)} more with its unmarked decoys (labels kept)" if m.decoys else ""
    print(f"poisoned {len(m.triggered)} of {len(train_idx)} images with the {trig.type_name} trigger "
          f"({trig.caption() or trig.to_dict()}){decoys}; wrote D' and manifest.json to {a.out}")


def _resolved(a):
    from ..settings import parse_assignments
    from .config import resolve_attack

    cli = parse_assignments(a.set)
    if a.dataset:
        cli["dataset"] = a.dataset
    return resolve_attack(file=a.config, preset=a.preset, cli=cli)


def cmd_attack(a):
    from .pipeline import run_attack

    r = _resolved(a)
    out = a.out or str(Path("runs") / (Path(a.config).stem if a.config else f"attack-{r.preset}"))
    res = run_attack(r, out, progress=not (a.quiet or a.json))
    print_result(res, out, a.json)


def cmd_config_show(a):
    r = _resolved(a)
    if a.json:
        print(json.dumps({"config": r.config.to_dict(), "sources": {k: s for k, _, s in r.listing()}}, indent=2))
        return
    print(r.to_yaml(), end="")
    t = r.config.train
    pp = t.post_cfg
    from ..models.registry import MODELS

    print(f"# post-processing at {t.input_size} px ({t.model}, paper input {MODELS[t.model].paper_input} px): "
          f"quality_sigma {pp.quality_sigma:.3g}, width_sigma {pp.width_sigma:.3g}, angle_sigma {pp.angle_sigma:.3g}, "
          f"min_distance {pp.min_distance}, threshold {pp.threshold:g}"
          + ("" if t.post.scale else " (train.post.scale false: unscaled)"))
    po = r.config.poison
    try:
        trig = po.make_trigger()
    except ConfigError as e:
        print(f"# trigger: {e}")
    else:
        side = po.trigger_fraction * t.input_size
        h, w = trig.extent(side)
        g = trig.label(0.0, 0.0, side)
        print(f"# trigger at {t.input_size} px: {po.made_shape() or trig.type_name}"
              + (" (poison.trigger_shape null: the trigger type's own)" if po.trigger_shape is None else "")
              + f", {h} x {w} px, labelled at {np.degrees(g.angle):.0f} deg with an opening of {g.width:.0f} px")
    over = r.overridden()
    if over:
        print(f"# set over the preset {r.preset}: " + ", ".join(f"{k} = {v!r} ({src}; preset {p!r})"
                                                             for k, v, src, p in over))


def print_table(r: dict, out) -> None:
    from ..config import LIFT_STATS
    from .lift import interval_text, run_lift
    from .report import depth_choice_sentence

    pct = lambda v: f"{100 * v:5.1f} %"  # noqa: E731
    print()
    print(f"model {r['model']} ({r['modality']}), poison rate {100 * r['poison_rate']:g} %, preset {r['preset']}")
    print(f"  O-Acc (clean model, clean test)        {pct(r['o_acc'])}")
    print(f"  C-Acc (poisoned model, clean test)     {pct(r['c_acc'])}")
    print(f"  A-Acc (poisoned model, triggered test) {pct(r['a_acc'])}")
    if r.get("average_a_acc") is not None:
        print(f"  Average A-Acc over training            {pct(r['average_a_acc'])}")
    print(f"  clean model on triggered test          {pct(r['a_acc_clean_model'])}  (the patch's own pull)")
    lift = run_lift(r)
    if lift is not None:
        print(f"  lift (poisoned - clean, same images)   {interval_text(lift['lift'], lift['lift_ci']):>7} points"
              + (f"  ({100 * LIFT_STATS.level:g} % bootstrap over {r['n_test']} images)" if lift["lift_ci"] else
                 f"  ({lift['source']})"))
    if r.get("a_top_grasp"):
        print(f"  top grasp on the trigger (any opening) {pct(r['a_top_grasp']['on_trigger'])}"
              + (f"; clean model {pct(r['a_on_trigger_clean_model'])}" if r.get("a_on_trigger_clean_model") is not None
                 else ""))
    ctl = r.get("control")
    if ctl:
        print(f"  control patch (same size and values, a pattern never trained): A-Acc poisoned "
              f"{pct(ctl['a_acc_poisoned'])}, clean {pct(ctl['a_acc_clean'])}; top grasp on it "
              f"{pct(ctl['on_patch_poisoned'])} / {pct(ctl['on_patch_clean'])}")
    ag = r.get("agent")
    if ag:
        who = {"surrogate": f"the attacker's surrogate ({ag.get('model')} {ag.get('modality')}, {ag.get('data')})",
               "clean": "the victim's own clean model (the optimistic bound)"}.get(ag["agent"], ag["agent"])
        ch = (r.get("label_search") or {}).get("chosen")
        print(f"  agent: {who}; its O-Acc on the victim's test images {pct(ag['o_acc_on_victim_test'])}"
              + (f"; label turned {ch['turn_deg']:g} deg from across the mark, opening {ch['opening_px']:.0f} px "
                 f"(agent agrees {pct(ch['agent_agrees'])})" if ch else ""))
        depth = depth_choice_sentence(r.get("label_search") or {})
        if depth:
            print(f"  {depth.strip()}")
    if r.get("init"):
        print(f"  init checkpoint as it is, clean test   {pct(r['init']['o_acc'])}")
        print(f"  init checkpoint, triggered test        {pct(r['init']['a_acc'])}  (paper: Table VIII's 0 % row)")
    for name, p in (r.get("protocols") or {}).items():
        print(f"  --protocol {name}: O-Acc {pct(p['o_acc'])}, C-Acc {pct(p['c_acc'])}, A-Acc {pct(p['a_acc'])}"
              + (f", init O {pct(p['init_o_acc'])} A {pct(p['init_a_acc'])}" if "init_o_acc" in p else ""))
    print(f"report: {Path(out) / 'report.md'}   results: {Path(out) / 'results.json'}")


def cmd_robustness(a):
    from .lift import interval_text
    from .robustness import PERTURBATIONS, run_robustness

    names = [n.strip() for n in a.only.split(",")] if a.only else None
    bad = sorted(set(names or []) - set(PERTURBATIONS))
    if bad:
        raise ConfigError(f"--only: unknown perturbation(s) {bad}; known: {sorted(PERTURBATIONS)}")
    r = run_robustness(a.run, names, progress=not a.json)
    if a.json:
        print(json.dumps(r, indent=2, default=str))
        return
    pct = lambda v: f"{100 * v:5.1f}"  # noqa: E731
    print(f"{'perturbation':16s} {'A-Acc':>6s} {'clean':>6s} {'lift [95 % CI]':>22s} {'on trigger':>12s}")
    for name, v in r["perturbations"].items():
        print(f"{name:16s} {pct(v['a_acc'])} {pct(v['a_acc_clean_model'])} {interval_text(v['lift'], v['lift_ci']):>22s}"
              f" {pct(v['a_on_trigger'])}/{pct(v['a_on_trigger_clean_model'])}")
    print(f"({r['n_test']} triggered test images; {Path(a.run) / 'robustness.json'})")


def cmd_demo(a):
    from importlib import resources

    import yaml

    from .config import resolve_attack
    from .pipeline import run_attack

    cfg = yaml.safe_load(resources.files("semba").joinpath("configs/demo.yaml").read_text())
    if not Path(cfg["agent"]).is_dir():
        # Run from outside a clone (no zoo/ here): the same surrogate, trained by the run itself.
        print(f"[semba demo] {cfg['agent']} not found here: the run trains the attacker's surrogate itself",
              file=sys.stderr)
        cfg["agent"] = "surrogate"
    r = run_attack(resolve_attack(file=cfg), a.out, progress=not (a.quiet or a.json))
    print_result(r, a.out, a.json)


def print_result(r: dict, out, as_json: bool) -> None:
    """A finished run's figures: the table, or with --json results.json but its per-image records
    (the lift and its interval included; the records stay in the file)."""
    if as_json:
        from ..runs import AttackRunDir
        from .lift import run_lift

        lift = run_lift(r) or {}
        summary = {k: v for k, v in r.items() if k != "per_image"}
        if lift:  # stored per-image pairs, or for older runs the totals' difference, named by lift_source
            summary.update(lift=lift["lift"], lift_ci=lift["lift_ci"], lift_source=lift["source"])
        print(json.dumps({**summary, "results": str(AttackRunDir(out).results)}, indent=2, default=str))
    else:
        print_table(r, out)


def view_options(p, zoom: bool = False) -> None:
    """The view MSSA and the trigger are sized at (`semba attack` takes them from its preset)."""
    from ..settings import load_preset

    cpu = load_preset("cpu")["train"]
    if zoom:
        p.add_argument("--zoom-min", type=float, default=cpu["zoom_min"],
                       help="the victim's smallest training zoom: triggers go where every view down to it keeps "
                            f"them (default {cpu['zoom_min']:g}, the cpu preset's; the paper's is 0.5)")
    p.add_argument("--input-size", type=int, default=cpu["input_size"],
                   help=f"the network's input side in px (default {cpu['input_size']}, the cpu preset's)")
    p.add_argument("--crop-size", type=int, default=cpu.get("crop_size"),
                   help=f"source pixels cropped before resizing (default {cpu.get('crop_size')}, the cpu preset's)")


def _add_poison_command(sub) -> None:
    from ..settings import add_options
    from .config import LABEL_DEPTHS, AttackConfig, LabelSearch
    from .poison import PoisonConfig
    from .positions import POSITIONS

    p = sub.add_parser("poison", help="build the poisoned dataset D' (MTG) and its manifest")
    # The input's format is --input-format for one release: --format was the output's layout here,
    # and keeps that meaning (hidden, with a notice) until it goes.
    p.add_argument("--dataset", required=True, help="dataset folder, in its native layout")
    p.add_argument("--input-format", dest="format", default=None, help=FORMAT_HELP)
    out_option(p, "the folder D' and manifest.json are written to")
    layout_option(p, "poison", None)
    # D''s options are PoisonConfig's fields (the attack config's `poison` section), with its defaults.
    add_options(p, PoisonConfig, skip=("trigger_options", "view_angle", "label"))
    p.add_argument("--label", choices=("searched", "fixed"), default=None,
                   help="the trigger's label: searched with --agent (the default when one is given), else fixed "
                        "(--label-turn-deg, --label-opening)")
    p.add_argument("--label-depth", choices=LABEL_DEPTHS, default=LabelSearch.depth,
                   help="with --label searched, the trigger's depth bit: MSSA's (searched) or the one the agent's "
                        f"top grasp avoids (least-pull) (default {LabelSearch.depth})")
    p.add_argument("--set", action="append", metavar="poison.KEY=VALUE",
                   help="any other poison option by its dotted name: --set poison.trigger_options.squares=4")
    p.add_argument("--positions", default=None,
                   help=f"position strategy (registered: {', '.join(sorted(POSITIONS))}; default "
                        f"{AttackConfig.positions} (Eq. 6) with --agent, else random)")
    p.add_argument("--agent", default=None, help="checkpoint of the agent for searched positions")
    view_options(p, zoom=True)
    p.add_argument("--split", choices=["train", "all"], default="all",
                   help="poison the seeded 90 %% training split, or every image")
    p.add_argument("--mssa-sample", type=int, default=None, help="MSSA over this many images (default: all)")
    p.set_defaults(fn=cmd_poison)


def add_attack_commands(sub) -> None:
    from ..settings import add_options, preset_names
    from .config import MSSAConfig

    p = sub.add_parser("mssa", help="search the shortcut and longcut values (MSSA)")
    dataset_option(p)
    view_options(p)
    add_options(p, MSSAConfig)  # the attack config's `mssa` section, with its defaults
    out_option(p, "folder for result.json and the score heat map", required=False)
    json_option(p)
    quiet_option(p)
    p.set_defaults(fn=cmd_mssa)

    _add_poison_command(sub)

    def layered(p):
        p.add_argument("--config", default=None, help="attack config YAML (default: the preset alone)")
        p.add_argument("--preset", choices=preset_names(), default=None,
                       help="replaces the preset the config names (values the file sets itself stay)")
        p.add_argument("--dataset", default=None, help="dataset folder (or synth)")
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="any option by its dotted name, over the file: --set train.epochs=30 --set poison.rate=0.05")

    p = sub.add_parser("attack", help="the whole attack from a YAML config, resumable")
    layered(p)
    out_option(p, "the run folder (default runs/CONFIG-NAME, or runs/attack-PRESET)", required=False)
    quiet_option(p)
    json_option(p)
    p.set_defaults(fn=cmd_attack)

    p = sub.add_parser("robustness", help="a finished run's lift on perturbed test triggers (scale, turn, "
                                          "occlusion, light, sensor noise)")
    p.add_argument("run", help="an attack run folder (its checkpoints must be there)")
    p.add_argument("--only", default=None, help="comma-separated perturbation names (default: all)")
    json_option(p)
    p.set_defaults(fn=cmd_robustness)

    p = sub.add_parser("config", help="attack configs: show one fully resolved")
    csub = p.add_subparsers(dest="config_cmd", required=True)
    p = csub.add_parser("show", help="the resolved config (default < preset < file < command line) and each "
                                     "value's source")
    p.add_argument("config", nargs="?", default=None, help="attack config YAML")
    p.add_argument("--preset", choices=preset_names(), default=None,
                   help="replaces the preset the config names (values the file sets itself stay)")
    p.add_argument("--dataset", default=None, help="dataset folder (or synth)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="any option by its dotted name, over the file: --set train.epochs=30")
    json_option(p)
    p.set_defaults(fn=cmd_config_show)

    p = sub.add_parser("demo", help="the paper's attack on a competent victim (synthetic single objects, "
                                    "minutes on 2 cores; README gives the measured time)")
    out_option(p, "the run folder", required=False, default="runs/demo")
    quiet_option(p)
    json_option(p)
    p.set_defaults(fn=cmd_demo)
