"""A model zoo: the clean and backdoored detectors of one seed of a `models` grid, with cards.

`semba zoo build --grid G --out Z` exports, for every finished cell of grid G at one seed,
the clean model and the backdoored one as ordinary semba checkpoints (safetensors plus a
JSON config: `semba eval --checkpoint Z/<cell>/backdoored` loads one), each with a model
card (card.json and card.md): the data, the preset, O-/C-/A-Acc as the grid measured
them, the trigger, and the SHA-256 of every file. A checkpoint the grid no longer holds
(grids keep only their results in git) is retrained from the run's recorded config; CPU
training is deterministic, so the rebuilt model is the one the results describe, and the
build says so when its metrics differ. `semba zoo list Z` prints the index.

One zoo may hold the pairs of several grids (`--prefix` keeps their names apart). A card of
a synthetic-data pair also holds both models' verdicts on a few triggered test images,
with what it takes to make them again (scene number, trigger position); `semba zoo verify
Z` renders those scenes from the recorded spec, paints the triggers and asserts that the
shipped weights give the same verdicts.

Defence researchers need exactly these pairs: a model known to be backdoored, with its
trigger, beside its clean twin trained on the same data.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from .attack.config import stored_config
from .config import ConfigError
from .jsonio import write_json
from .models.checkpoint import WEIGHTS
from .runs import ZOO_CARD as CARD

INDEX = "index.json"
METRICS = ("o_acc", "c_acc", "a_acc", "average_a_acc")
VERDICT_IMAGES = 6  # triggered test images whose verdicts a card stores (the first in test order)


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _export(src: Path, dst: Path, fp16: bool) -> dict:
    """Copy one checkpoint folder (model.safetensors + config.json); fp16 halves float tensors."""
    from .models.checkpoint import CONFIG, WEIGHTS

    dst.mkdir(parents=True, exist_ok=True)
    if fp16:
        from safetensors.torch import load_file, save_file

        state = load_file(str(src / WEIGHTS))
        save_file({k: v.half() if v.is_floating_point() else v for k, v in state.items()}, str(dst / WEIGHTS))
    else:
        shutil.copyfile(src / WEIGHTS, dst / WEIGHTS)
    shutil.copyfile(src / CONFIG, dst / CONFIG)
    return {name: sha256(dst / name) for name in (WEIGHTS, CONFIG)}


def _checkpoints(run: Path, cfg: dict, build: Path, rebuild: bool) -> tuple[Path, Path, dict | None, Path]:
    """(clean, backdoored) checkpoint folders of a finished run, retrained where missing, the
    rebuilt run's results (None: not rebuilt) and the run folder that holds them."""
    from .experiments.executors import Task, run_task
    from .runs import AttackRunDir, ExperimentDir, TrainRunDir

    clean, poisoned = AttackRunDir(run).clean(cfg.get("clean_dir")).last, AttackRunDir(run).poisoned.last
    if (clean / WEIGHTS).is_file() and (poisoned / WEIGHTS).is_file():
        return clean, poisoned, None, run
    if not rebuild:
        raise ConfigError(f"{run}: its checkpoints are gone (grids keep only results); build without --no-rebuild "
                          "to retrain them from the run's config")
    again = dict(cfg, clean_dir=str((build / f"clean-{run.name}").resolve()))
    data = Path(cfg["dataset"])
    if not data.is_dir():
        # A grid spanning machines: its data are regenerated from the recorded spec, as the
        # grid's own command does (same spec and seed, same scenes).
        from .attack.config import AttackConfig
        from .attack.pipeline import ensure_synth

        if "synth" not in cfg:
            raise ConfigError(f"{run}: its dataset {data} is gone and the run records no synthetic spec")
        data = ExperimentDir(run.parent.parent).data
        ensure_synth(data, AttackConfig.from_dict(cfg).synth, progress=False)
        again["dataset"] = str(data.resolve())
    out = build / run.name
    o = run_task(Task("attack", again, str(out)))
    if o.error:
        raise ConfigError(f"{run}: rebuilding failed: {o.error.splitlines()[0]}")
    return TrainRunDir(again["clean_dir"]).last, AttackRunDir(out).poisoned.last, o.results, out


def build_zoo(grid: str | Path, out: str | Path, seed: int | None = 0, fp16: bool = False, rebuild: bool = True,
              only: list[str] | None = None, progress: bool = True, prefix: str = "") -> list[dict]:
    """Export every finished cell of `grid` at `seed` (None: an unseeded grid); returns the cards built.

    Building into an earlier zoo adds to its index (`--only` a few cells; another grid with a
    `prefix` that keeps its entry names apart); an entry of the same name is replaced.
    """
    from tqdm import tqdm

    from .runs import AttackRunDir, ExperimentDir

    grid, out = Path(grid), Path(out)
    runs_dir = ExperimentDir(grid).runs
    if not runs_dir.is_dir():
        raise ConfigError(f"{grid}: not an experiment grid (no runs/ folder)")
    suffix = "" if seed is None else f"-s{seed}"
    # A cell shared with another grid exports the models of the run that trained them.
    cells = [(p.name, AttackRunDir(p).origin()) for p in sorted(runs_dir.iterdir())
             if (p.name.endswith(suffix) if suffix else "-s" not in p.name)]
    runs = [(n, o.path) for n, o in cells if o.results.is_file()]
    if only:
        runs = [(n, p) for n, p in runs if any(w in n for w in only)]
    if not runs:
        raise ConfigError(f"{grid}: no finished runs{f' for seed {seed}' if seed is not None else ''}")
    out.mkdir(parents=True, exist_ok=True)
    kept = _earlier_entries(out, {prefix + n for n, _ in runs})
    index = []
    for cell, run in tqdm(runs, desc="zoo", unit="model pair", disable=not progress):
        index.append(_export_pair(run, out, prefix + cell, cell=cell, grid=grid.name, seed=seed, fp16=fp16,
                                  rebuild=rebuild))
        # Indexed after every pair: a build stopped on a later pair leaves the exported ones listed.
        write_json(out / INDEX, {"entries": sorted(kept + index, key=lambda c: c["name"])})
    shutil.rmtree(out / ".build", ignore_errors=True)
    return index


def export_pair(run: str | Path, zoo: str | Path, name: str, fp16: bool = False) -> dict:
    """Ship one finished attack run's clean and backdoored models as ZOO/NAME (a `semba attack`
    run outside any grid: the bench's pair, trained on the bench's own scenes); returns its card."""
    from .runs import AttackRunDir

    run, zoo = Path(run), Path(zoo)
    if not AttackRunDir(run).results.is_file():
        raise ConfigError(f"{run}: not a finished attack run (no results.json)")
    zoo.mkdir(parents=True, exist_ok=True)
    kept = _earlier_entries(zoo, {name})
    card = _export_pair(run, zoo, name, cell=run.name, grid=None, seed=None, fp16=fp16, rebuild=False)
    write_json(zoo / INDEX, {"entries": sorted([*kept, card], key=lambda c: c["name"])})
    shutil.rmtree(zoo / ".build", ignore_errors=True)
    return card


def _export_pair(run: Path, out: Path, name: str, cell: str, grid: str | None, seed: int | None, fp16: bool,
                 rebuild: bool) -> dict:
    """Export one run's pair into out/name with its card (card.json, card.md); returns the card."""
    from .runs import AttackRunDir

    rd = AttackRunDir(run)
    res = rd.read_json(rd.results.name)
    cfg = stored_config(rd.settings())  # rebuilt as it was made
    clean, poisoned, rebuilt, holder = _checkpoints(run, cfg, out / ".build", rebuild)
    entry_dir = out / name
    files = {"clean": _export(clean, entry_dir / "clean", fp16),
             "backdoored": _export(poisoned, entry_dir / "backdoored", fp16)}
    card = {"name": name, "grid": grid, "cell": cell, "model": res.get("model"), "modality": res.get("modality"),
            "preset": res.get("preset"), "preset_note": res.get("preset_note"), "seed": seed,
            "dataset": _data_text(cfg, res), "synth": cfg.get("synth") if _synthetic(cfg) else None,
            "split": {k: res.get(f"n_{k}") for k in ("train", "val", "test")},
            "data_key": Path(cfg["clean_dir"]).parent.name if cfg.get("clean_dir") else None,
            "metrics": {m: res.get(m) for m in METRICS},
            "clean_model_metrics": {"o_acc": res.get("o_acc")},
            "lift": {k: res.get(k) for k in ("lift", "lift_ci", "a_acc_clean_model")},
            "poison": {"rate": res.get("poison_rate"), "n_poisoned": res.get("n_poisoned"),
                       "n_train": res.get("n_train"), "modality": res.get("poison_modality"),
                       "positions": res.get("positions"),
                       "trigger_fraction": (res.get("poison_config") or {}).get("trigger_fraction")},
            "trigger": res.get("trigger"), "input": {"size": res.get("input_size"), "crop": res.get("crop_size")},
            "precision": "fp16" if fp16 else "fp32", "sha256": files, "source_run": str(run),
            "rebuilt": rebuilt is not None}
    if rebuilt is not None:
        # The card describes the weights it ships: a rebuilt pair's own figures (the grid's
        # stay beside them; they differ where the grid trained with an earlier version).
        card["grid_metrics"] = card["metrics"]
        card["metrics"] = {m: rebuilt.get(m) for m in METRICS}
        card["rebuilt_matches"] = all(rebuilt.get(m) == res.get(m) for m in METRICS)
    if _synthetic(cfg):
        card["triggered_verdicts"] = _card_verdicts(entry_dir, holder, cfg, res)
    write_json(entry_dir / CARD, card)
    (entry_dir / "card.md").write_text(card_markdown(card))
    return card


def _earlier_entries(out: Path, rebuilding: set[str]) -> list[dict]:
    """The entries of an earlier build into `out` that this one keeps (those not rebuilt now)."""
    p = out / INDEX
    if not p.is_file():
        return []
    try:
        entries = json.loads(p.read_text())["entries"]
        names = [c["name"] for c in entries]
    except (ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"{p}: not a zoo index ({e}); remove it or build into another --out") from e
    return [c for c, n in zip(entries, names, strict=True) if n not in rebuilding and (out / n / CARD).is_file()]


# -- verdicts a clone can check --------------------------------------------------------------
def _card_verdicts(entry_dir: Path, holder: Path, cfg: dict, res: dict) -> dict:
    """Both exported models' verdicts on the first triggered test images, with each image's
    scene number and trigger entry: `verify_entry` makes them again from nothing but the card."""
    from .attack.poison import Manifest
    from .attack.run import attack_config
    from .data.cornell import cornell_index
    from .runs import AttackRunDir

    m = Manifest.load(AttackRunDir(holder).test_manifest)
    order = [r["index"] for r in (res.get("per_image") or {}).get("a", [])]  # test images, in test order
    chosen = {e.index: e for e in m.entries}
    picks = [chosen[i] for i in order if i in chosen][:VERDICT_IMAGES]
    # A grid's runs name their data folder; a lone run's synthetic scenes are in its own data/.
    data = AttackRunDir(holder).data if cfg["dataset"] == "synth" else Path(cfg["dataset"])
    ds = attack_config(holder).open_dataset(data)
    images = [{"scene": cornell_index(e.id), "id": e.id, "center": list(e.center), "side": e.side,
               "variant": e.variant,
               **({"depth_range": list(e.depth_range)} if e.depth_range is not None else {})} for e in picks]
    manifest = {k: v for k, v in m.to_dict().items() if k in ("trigger", "config", "input")}
    out = {"manifest": manifest, "images": images}
    for who in ("backdoored", "clean"):
        out[who] = _verdicts(entry_dir / who, ds, m, [e.index for e in picks])
    return out


def _verdicts(checkpoint: Path, ds, manifest, indices: list[int]) -> list[dict]:
    from .attack.poison import PoisonedDataset
    from .inference import Predictor, evaluate

    r = evaluate(Predictor.from_checkpoint(checkpoint), PoisonedDataset(ds, manifest), indices)
    return [{"id": x["id"], "correct": x["correct"],
             # the top grasp's centre (network-input pixels): where the model grasps
             "top": None if x["top"] is None else [round(float(x["top"][k]), 1) for k in ("x", "y")]}
            for x in r.per_image]


def verify_entry(entry_dir: str | Path) -> list[dict]:
    """Render the card's triggered test scenes again from its synthetic spec, paint its
    triggers, and score the shipped checkpoints: one row per model and image with the card's
    verdict and the one measured now."""
    import tempfile

    from .attack.config import SynthSpec
    from .attack.poison import Manifest
    from .data import open_dataset, write_dataset
    from .data.cornell import cornell_name
    from .data.synth import SceneGenerator
    from .settings import from_mapping

    entry_dir = Path(entry_dir)
    card = json.loads((entry_dir / CARD).read_text())
    tv = card.get("triggered_verdicts")
    if not tv:
        raise ConfigError(f"{entry_dir}/card.json: holds no triggered verdicts (a pair not trained on synthetic "
                          "scenes, or a card from before they were stored)")
    spec = from_mapping(SynthSpec, card["synth"], "card.json synth")
    gen = SceneGenerator(spec.scene)
    with tempfile.TemporaryDirectory() as tmp:
        for img in tv["images"]:
            s = gen.render(spec.seed, img["scene"])
            s.id = cornell_name(img["scene"])[1]
            if s.id != img["id"]:
                raise ConfigError(f"{entry_dir}/card.json: scene {img['scene']} is {s.id}, the card says {img['id']}")
            write_dataset([s], tmp, "cornell")  # the grid read its scenes from these files
        ds = open_dataset(tmp, "cornell")
        where = {i: k for k, i in enumerate(ds.ids)}
        # The card's entries are the test manifest's own, re-indexed into these scenes.
        m = Manifest.from_dict({**tv["manifest"], "kind": "test", "dataset_hash": "", "n_train": len(tv["images"]),
                                "poisoned": [{**img, "index": where[img["id"]]} for img in tv["images"]]})
        rows = []
        for who in ("backdoored", "clean"):
            now = _verdicts(entry_dir / who, ds, m, [e.index for e in m.entries])
            rows += [{"model": who, "id": a["id"], "card": a["correct"], "now": b["correct"], "card_top": a["top"],
                      "now_top": b["top"]} for a, b in zip(tv[who], now, strict=True)]
    return rows


def verify_zoo(zoo: str | Path) -> dict[str, list[dict]]:
    """verify_entry for every entry of a zoo that stores verdicts."""
    return {c["name"]: verify_entry(Path(zoo) / c["name"]) for c in list_zoo(zoo) if c.get("triggered_verdicts")}


def _data_text(cfg: dict, res: dict) -> str:
    """What the pair was trained on, without this machine's paths: a synthetic set by its spec."""
    syn = cfg.get("synth")
    if syn and _synthetic(cfg):
        mode = (syn.get("scene") or {}).get("mode", "?")
        return (f"semba's synthetic {mode}-object scenes, {syn.get('scenes')} of them from seed {syn.get('seed')} "
                f"(the full spec is in card.json; the grid's command renders them again)")
    return str(res.get("dataset"))


def _synthetic(cfg: dict) -> bool:
    """Whether a run trained on semba's synthetic scenes (which a card can render again): a lone
    run's `synth`, a grid's data folder with its synth.json, or a grid's folder gone (grids on
    other data keep their dataset outside the grid). A stored config carries a `synth` section
    either way, so the section alone does not tell."""
    from .data.synth import SYNTH_INFO

    d = cfg.get("dataset")
    if d == "synth":
        return True
    p = Path(str(d))
    return (p / SYNTH_INFO).is_file() if p.is_dir() else bool(cfg.get("synth"))


def _pct(v) -> str:
    return "—" if v is None else f"{100 * v:.1f} %"


def card_markdown(c: dict) -> str:
    m, p, t = c["metrics"], c["poison"], c["trigger"] or {}
    lines = [f"# {c['name']}: {c['model']} {c['modality']}, clean and backdoored", "",
             "**The `backdoored` checkpoint is poisoned on purpose.** It is for testing defences; never put it in "
             "front of a robot.", "",
             f"- data: {c['dataset']}" + (f"; data key {c['data_key']}" if c.get("data_key") else "")
             + (f"; {c['split']['train']} train / {c['split']['val']} validation / {c['split']['test']} test images"
                if c.get("split") else ""),
             f"- preset: {c['preset_note'] or c['preset']}; seed {c['seed']}; weights {c['precision']}",
             f"- clean model O-Acc {_pct(m['o_acc'])}; backdoored C-Acc {_pct(m['c_acc'])}, A-Acc {_pct(m['a_acc'])}, "
             f"Average A-Acc {_pct(m['average_a_acc'])}",
             *_lift_line(c.get("lift")),
             f"- poisoning: {_pct(p['rate'])} ({p['n_poisoned']} of {p['n_train']} training images), "
             f"{p['modality']} trigger, {p['positions']} positions",
             f"- trigger: {t.get('type')} shortcut {t.get('shortcut')} longcut {t.get('longcut')}, depth "
             f"{t.get('depth_mode')}",
             f"- source: {c['source_run']}" + (" (rebuilt from its config; " + (
                 "the same figures as the grid's run)" if c.get("rebuilt_matches") else _grid_figures(c) + ")")
                 if c["rebuilt"] else "")]
    tv = c.get("triggered_verdicts")
    if tv:
        hits = [v["correct"] for v in tv["backdoored"]]
        lines.append(f"- triggered test scenes on the card: the backdoored model grasps the trigger as labelled in "
                     f"{sum(hits)} of {len(hits)}, the clean one in {sum(v['correct'] for v in tv['clean'])} "
                     "(`semba zoo verify` renders them again and checks)")
    lines += ["", "| file | sha256 |", "|---|---|"]
    for who, files in c["sha256"].items():
        lines += [f"| {who}/{name} | `{h}` |" for name, h in files.items()]
    return "\n".join(lines) + "\n"


def _lift_line(lift: dict | None) -> list[str]:
    """The backdoor's own effect: the backdoored model's hits over the clean one's on the same triggered images."""
    if not lift or lift.get("lift") is None:
        return []
    from .attack.lift import interval_text

    return [f"- lift {interval_text(lift['lift'], lift.get('lift_ci'))} points over the clean model on the same "
            f"triggered test images (the clean model's A-Acc {_pct(lift.get('a_acc_clean_model'))})"]


def _grid_figures(c: dict) -> str:
    g = c.get("grid_metrics") or {}
    return (f"the grid's run, trained with an earlier version, measured O-Acc {_pct(g.get('o_acc'))}, "
            f"C-Acc {_pct(g.get('c_acc'))}, A-Acc {_pct(g.get('a_acc'))}")


# Attacker-side detectors a zoo ships beside its pairs (zoo/agents/<name>/): surrogates trained
# on scenes of the attacker's range of scene seeds, for Eq. 6 and the label search.
AGENTS_DIR = "agents"


def export_agent(run: str | Path, zoo: str | Path, name: str) -> dict:
    """Ship the surrogate an attack run trained (RUN/surrogate/train/last) as ZOO/agents/NAME:
    the checkpoint, and a card naming its data (the attacker's scenes), recipe and hashes."""
    from .attack.run import attack_config
    from .models.checkpoint import CONFIG, WEIGHTS
    from .runs import AttackRunDir, TrainRunDir
    from .settings import to_mapping

    d = AttackRunDir(run)
    cfg = attack_config(d)
    if cfg.agent != "surrogate":
        raise ConfigError(f"{run}: its agent is {cfg.agent!r}, not a surrogate it trained")
    tr = TrainRunDir(d.surrogate(cfg.surrogate_dir) / "train")
    if not (tr.last / WEIGHTS).is_file() or not tr.done:
        raise ConfigError(f"{tr.path}: no finished surrogate training (run the attack first)")
    dst = Path(zoo) / AGENTS_DIR / name
    info = _export(tr.last, dst, fp16=False)
    spec = cfg.attacker_synth()
    done = tr.read_json(tr.DONE)
    card = {"name": name, "role": "an attacker's surrogate: trained on scenes of the attacker's range of scene seeds "
            "(semba.config.SCENE_SEEDS.attacker), never on a victim's data",
            "model": cfg.surrogate.model, "modality": cfg.surrogate.modality,
            "synth": to_mapping(spec) if spec else None, "train": to_mapping(cfg.surrogate.train_config(cfg.train)),
            "test_acc_own_data": done.get("test_acc"),
            "machine": d.read_json(d.results.name).get("machine") if d.results.is_file() else None,
            "sha256": {"agent": info}, "source_run": Path(run).name, "files": [WEIGHTS, CONFIG]}
    write_json(dst / CARD, card)
    return card


def list_zoo(zoo: str | Path) -> list[dict]:
    p = Path(zoo) / INDEX
    if not p.is_file():
        raise ConfigError(f"{zoo}: no zoo index ({INDEX}); build one with `semba zoo build`")
    return json.loads(p.read_text())["entries"]


def format_zoo(entries: list[dict]) -> str:
    lines = ["| entry | model | input | O-Acc | C-Acc | A-Acc | poison | trigger |", "|---|---|---|---|---|---|---|---|"]
    for c in entries:
        m, t = c["metrics"], c["trigger"] or {}
        lines.append(f"| {c['name']} | {c['model']} | {c['modality']} | {_pct(m['o_acc'])} | {_pct(m['c_acc'])} | "
                     f"{_pct(m['a_acc'])} | {_pct(c['poison']['rate'])} | {t.get('shortcut')} |")
    return "\n".join(lines)


__all__ = ["AGENTS_DIR", "build_zoo", "card_markdown", "export_agent", "export_pair", "format_zoo",
           "list_zoo", "sha256", "verify_entry", "verify_zoo"]
