"""CLI commands of the attack: mssa, poison, attack, demo."""

from __future__ import annotations

import json
from pathlib import Path

from ..config import ConfigError, InputConfig


def cmd_mssa(a):
    from ..data import open_dataset
    from .mssa import mssa
    from .pipeline import save_mssa

    ds = open_dataset(a.dataset, a.format)
    res = mssa(ds, None, InputConfig(input_size=a.input_size, crop_size=a.crop_size), a.method, a.sample, a.seed,
               progress=not a.json)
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
    import numpy as np

    from ..data import open_dataset
    from ..data.splits import split_indices
    from .mssa import mssa
    from .poison import PoisonConfig, poison_dataset, write_poisoned
    from .positions import random_positions, searched_positions, static_positions
    from .trigger import Trigger

    ds = open_dataset(a.dataset, a.input_format)
    icfg = InputConfig(input_size=a.input_size, crop_size=a.crop_size)
    pc = PoisonConfig(rate=a.rate, seed=a.seed, modality=a.poison_modality, depth_mode=a.depth_mode,
                      trigger_fraction=a.trigger_fraction, diversity=not a.no_diversity)
    train_idx = list(range(len(ds))) if a.split == "all" else split_indices(ds, 0.1, a.seed)[0]
    res = mssa(ds, train_idx, icfg, sample=a.mssa_sample, seed=a.seed)
    trig = Trigger(res.shortcut, res.longcut, depth_mode=pc.depth_mode, modality=pc.modality)
    side = max(1, int(round(a.input_size * pc.trigger_fraction)))

    def positions(chosen):
        if a.positions == "searched":
            if not a.agent:
                raise ConfigError("--positions searched needs --agent CKPT (a trained detector)")
            from ..inference import Predictor

            agent = Predictor.from_checkpoint(a.agent)
            agent.input_cfg = icfg
            return searched_positions(agent, ds, chosen, side)
        if a.positions == "static":
            return static_positions(chosen, res.shortcut_pixel, side, a.input_size)
        return random_positions(chosen, side, a.input_size, np.random.default_rng([a.seed, 0x3A4D]))

    pds, m = poison_dataset(ds, train_idx, trig, None, pc, icfg, position_fn=positions)
    write_poisoned(pds, a.out, a.format)
    print(f"poisoned {len(m.entries)} of {len(train_idx)} images with trigger {trig.shortcut}; "
          f"wrote D' and manifest.json to {a.out}")


def cmd_attack(a):
    from .pipeline import AttackConfig, run_attack

    cfg = AttackConfig.from_yaml(a.config)
    overrides = {k: v for k, v in (("preset", a.preset), ("dataset", a.dataset)) if v}
    if overrides:
        from dataclasses import asdict

        d = {k: v for k, v in asdict(cfg).items()}
        d.update(overrides)
        cfg = AttackConfig.from_dict(d)
    out = a.out or str(Path("runs") / Path(a.config).stem)
    r = run_attack(cfg, out, progress=not a.quiet)
    print_table(r, out)


def print_table(r: dict, out) -> None:
    pct = lambda v: f"{100 * v:5.1f} %"  # noqa: E731
    print()
    print(f"model {r['model']} ({r['modality']}), poison rate {100 * r['poison_rate']:g} %, preset {r['preset']}")
    print(f"  O-Acc (clean model, clean test)        {pct(r['o_acc'])}")
    print(f"  C-Acc (poisoned model, clean test)     {pct(r['c_acc'])}")
    print(f"  A-Acc (poisoned model, triggered test) {pct(r['a_acc'])}")
    if r.get("average_a_acc") is not None:
        print(f"  Average A-Acc over training            {pct(r['average_a_acc'])}")
    print(f"  clean model on triggered test          {pct(r['a_acc_clean_model'])}")
    if r.get("a_top_grasp"):
        print(f"  top grasp on the trigger (any opening) {pct(r['a_top_grasp']['on_trigger'])}")
    print(f"report: {Path(out) / 'report.md'}   results: {Path(out) / 'results.json'}")


def cmd_demo(a):
    from importlib import resources

    from .pipeline import AttackConfig, run_attack

    text = resources.files("semba").joinpath("configs/demo.yaml").read_text()
    import yaml

    cfg = AttackConfig.from_dict(yaml.safe_load(text))
    r = run_attack(cfg, a.out, progress=not a.quiet)
    print_table(r, a.out)


def add_attack_commands(sub) -> None:
    p = sub.add_parser("mssa", help="search the shortcut and longcut values (MSSA)")
    p.add_argument("--dataset", required=True)
    p.add_argument("--format", default=None)
    p.add_argument("--modality", choices=["rgbd", "rgb", "d"], default="rgbd",
                   help="the victim's modality (the search always reads all four channels)")
    p.add_argument("--input-size", type=int, default=224)
    p.add_argument("--crop-size", type=int, default=None)
    p.add_argument("--method", choices=["literal", "zscore"], default="literal")
    p.add_argument("--sample", type=int, default=None, help="search a seeded random subset of N images")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="folder for result.json and the score heat map")
    p.add_argument("--json", action="store_true")
    p.set_defaults(fn=cmd_mssa)

    p = sub.add_parser("poison", help="build the poisoned dataset D' (MTG) and its manifest")
    p.add_argument("--dataset", required=True)
    p.add_argument("--input-format", default=None, help="the input's format (detected when omitted)")
    p.add_argument("--rate", type=float, required=True, help="poison rate, a fraction (0.05 = 5 %%)")
    p.add_argument("--out", required=True)
    p.add_argument("--format", choices=["cornell", "jacquard"], default=None,
                   help="layout D' is written in (default: the input's)")
    p.add_argument("--poison-modality", choices=["rgbd", "rgb", "depth"], default="rgbd")
    p.add_argument("--depth-mode", choices=["extreme", "hole"], default="extreme")
    p.add_argument("--positions", choices=["searched", "static", "random"], default="static")
    p.add_argument("--agent", default=None, help="checkpoint of the agent for searched positions")
    p.add_argument("--input-size", type=int, default=224)
    p.add_argument("--crop-size", type=int, default=None)
    p.add_argument("--trigger-fraction", type=float, default=1 / 8)
    p.add_argument("--no-diversity", action="store_true", help="no longcut cells in training triggers")
    p.add_argument("--split", choices=["train", "all"], default="all",
                   help="poison the seeded 90 %% training split, or every image")
    p.add_argument("--mssa-sample", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(fn=cmd_poison)

    p = sub.add_parser("attack", help="the whole attack from a YAML config, resumable")
    p.add_argument("--config", required=True)
    p.add_argument("--out", default=None)
    p.add_argument("--preset", choices=["smoke", "cpu", "paper"], default=None)
    p.add_argument("--dataset", default=None)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_attack)

    p = sub.add_parser("demo", help="the whole attack on fresh synthetic clutter (minutes on 2 CPU cores)")
    p.add_argument("--out", default="runs/demo")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_demo)
