"""Run folders: one type that owns a run's layout, atomic writes, settings and history.

Every long job in semba (training, an attack, an experiment grid, a bench run, a
defence evaluation) writes one folder that a later stage reads. `RunDir` is the only
code that knows how: it records the settings a run was made with and refuses to
continue it with others (naming the options that differ), reads and appends the
one-line-per-epoch (or per-trial) history, and writes JSON atomically. The subclasses
name each kind of run's files, so no other module spells a run folder's paths.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .config import ConfigError
from .jsonio import write_json

# A poisoned dataset's record (which images, where, which trigger), beside D' and in a run.
MANIFEST = "manifest.json"
# MSSA's answer in a folder save_mssa wrote (a run's mssa/, a grid's mssa/METHOD/).
MSSA_RESULT = "result.json"
MSSA_SCORES = "scores.png"  # ... and its score map
# Per-epoch A-Acc and C-Acc: a run's training curves, a grid's one curve per cell.
CURVES = "curves.png"
# A zoo entry's model card (ZOO/NAME/card.json, beside its clean/ and backdoored/ checkpoints).
ZOO_CARD = "card.json"
SUMMARY = "summary.json"  # a bag gate run's figures, and a defence summary's


def zoo_card(checkpoint: str | Path) -> dict | None:
    """The card of the zoo pair a checkpoint belongs to (ZOO/NAME/backdoored or /clean), if any:
    a zoo checkpoint has no attack run beside it, so this is where its trigger is written."""
    p = Path(checkpoint).resolve().parent / ZOO_CARD
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text())
    except ValueError as e:
        raise ConfigError(f"{p}: not a zoo card ({e})") from e


def _plain(obj: Any) -> Any:
    return json.loads(json.dumps(obj))


def _diff(old: dict, new: dict, grow=(), keys=None, prefix: str = "") -> list[str]:
    """Dotted names of the settings that differ (nested mappings compared key by key)."""
    out = []
    for k in sorted(set(old) | set(new)):
        if k in grow or (keys is not None and k not in keys):
            continue
        a, b = old.get(k), new.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _diff(a, b, prefix=f"{prefix}{k}.")
        elif a != b:
            out.append(prefix + k)
    return out


class RunDir:
    """A run folder. `settings_file` holds what the run was asked to do."""

    settings_file = "settings.json"
    kind = "run"

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def __fspath__(self) -> str:
        return str(self.path)

    def exists(self, name: str | None = None) -> bool:
        return (self.path / name).exists() if name else self.path.exists()

    def mkdir(self) -> RunDir:
        self.path.mkdir(parents=True, exist_ok=True)
        return self

    # -- JSON ----------------------------------------------------------------------------------
    def write_json(self, name: str, obj, sort_keys: bool = False) -> Path:
        return write_json(self.path / name, obj, sort_keys=sort_keys)

    def read_json(self, name: str) -> Any:
        p = self.path / name
        if not p.exists():
            raise ConfigError(f"{p} not found: is {self.path} a finished {self.kind} folder?")
        try:
            return json.loads(p.read_text())
        except json.JSONDecodeError as e:
            raise ConfigError(f"{p}: not valid JSON ({e})") from None

    def settings(self) -> dict:
        return self.read_json(self.settings_file)

    # -- the settings guard ----------------------------------------------------------------------
    def guard(self, settings: dict, defaults: dict | None = None, grow: tuple[str, ...] = (),
              normalise=None, keys: tuple[str, ...] | None = None) -> None:
        """Record `settings`, or check that they equal the recorded ones.

        defaults: options added since older runs were made take these values (which keep the
        old behaviour), so old folders still resume. grow: keys that may differ (a bench run
        extended with more trials). normalise: maps a recorded mapping to today's form (old
        layouts of a config). keys: compare only these (the rest is recorded, not checked).
        The error names the options that differ.
        """
        self.mkdir()
        new = _plain(settings)
        p = self.path / self.settings_file
        if p.exists():
            old = self.read_json(self.settings_file)
            if normalise is not None:
                old = _plain(normalise(old))
            if defaults:
                old = {**_plain(defaults), **old}
            diff = _diff(old, new, grow, keys)
            if diff:
                raise ConfigError(f"{self.path} holds a {self.kind} with other settings ({', '.join(diff)}); "
                                  "use a new --out")
        self.write_json(self.settings_file, new, sort_keys=True)

    # -- history: one JSON object a line -----------------------------------------------------------
    def history(self, name: str = "metrics.jsonl", upto: int | None = None, key: str = "epoch") -> list[dict]:
        p = self.path / name
        if not p.exists():
            return []
        rows = []
        lines = p.read_text().splitlines()
        for n, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                # A line cut short by a kill is the last one; anything else is damage.
                if n == len(lines):
                    break
                raise ConfigError(f"{p}:{n}: not a JSON line") from None
        return [r for r in rows if upto is None or r[key] <= upto]

    def rewrite_history(self, rows: list[dict], name: str = "metrics.jsonl") -> None:
        tmp = self.path / (name + ".tmp")
        tmp.write_text("".join(json.dumps(r) + "\n" for r in rows))
        tmp.replace(self.path / name)

    def append_history(self, row: dict, name: str = "metrics.jsonl") -> None:
        with open(self.path / name, "a") as f:
            f.write(json.dumps(row) + "\n")
            f.flush()


class TrainRunDir(RunDir):
    """`semba train`: run.json, split.json, metrics.jsonl, epochs/epoch_NNN, best/, last/, done.json."""

    settings_file = "run.json"
    kind = "training run"
    SPLIT = "split.json"
    DONE = "done.json"

    @property
    def split(self) -> Path:
        return self.path / self.SPLIT

    @property
    def done_file(self) -> Path:
        return self.path / self.DONE

    @property
    def lock(self) -> Path:
        """Held while a process trains here, so runs sharing a clean model train it once."""
        return self.path / ".training.lock"

    @property
    def staging_best(self) -> Path:
        """best/ is written here first and renamed, so a kill never leaves half a best/."""
        return self.path / "best.tmp"

    @property
    def last(self) -> Path:
        return self.path / "last"

    @property
    def best(self) -> Path:
        return self.path / "best"

    def epoch(self, n: int) -> Path:
        return self.path / "epochs" / f"epoch_{n:03d}"

    @property
    def done(self) -> bool:
        return self.done_file.exists()

    @property
    def machine(self) -> dict | None:
        """The machine kind a finished training records (None: unfinished, or older than the record)."""
        return self.read_json(self.DONE).get("machine") if self.done else None

    @property
    def tensorboard(self) -> Path:
        return self.path / "tensorboard"


class AttackRunDir(RunDir):
    """`semba attack`: attack.json (the resolved config), config.yaml (with each value's source),
    split.json, mssa/, clean/ and surrogate/ (unless shared), label/result.json, poison/manifest.json,
    test_trigger/manifest.json, poisoned/, results.json, report.md, figures/."""

    settings_file = "attack.json"
    kind = "attack run"

    @property
    def split(self) -> Path:
        return self.path / "split.json"

    @property
    def config_yaml(self) -> Path:
        """The resolved config with each value's source, for a person to read."""
        return self.path / "config.yaml"

    @property
    def data(self) -> Path:
        return self.path / "data"

    @property
    def mssa(self) -> Path:
        return self.path / "mssa"

    @property
    def mssa_result(self) -> Path:
        return self.mssa / MSSA_RESULT

    @property
    def poison_manifest(self) -> Path:
        return self.path / "poison" / MANIFEST

    @property
    def test_manifest(self) -> Path:
        return self.path / "test_trigger" / MANIFEST

    @property
    def poisoned(self) -> TrainRunDir:
        return TrainRunDir(self.path / "poisoned")

    def clean(self, shared: str | None) -> TrainRunDir:
        return TrainRunDir(Path(shared) if shared else self.path / "clean")

    def surrogate(self, shared: str | None) -> Path:
        """The attacker's surrogate: its data (data/) and its training (train/)."""
        return Path(shared) if shared else self.path / "surrogate"

    @property
    def label_result(self) -> Path:
        return self.path / "label" / "result.json"

    @property
    def figures(self) -> Path:
        return self.path / "figures"

    @property
    def results(self) -> Path:
        return self.path / "results.json"

    @property
    def report(self) -> Path:
        return self.path / "report.md"

    @property
    def shared_from(self) -> Path:
        return self.path / "shared_from.txt"

    def origin(self, hops: int = 0) -> AttackRunDir:
        """The run that holds this one's results and settings: itself, or, for a grid cell
        identical to a run of another grid, that run. Such a cell's folder holds only
        shared_from.txt, naming the run relative to the cell's folder (older files: relative to
        the working directory), so a clone anywhere finds it and no result is stored twice."""
        if not self.shared_from.is_file():
            return self
        text = self.shared_from.read_text().strip()
        for cand in (self.path / text, Path(text)):  # an absolute path makes both the same
            if (cand / "shared_from.txt").is_file() and hops < 8:
                return AttackRunDir(os.path.normpath(cand)).origin(hops + 1)  # a cell copied from a sharing grid
            if (cand / "results.json").is_file():
                return AttackRunDir(os.path.normpath(cand))  # grids/a/runs/x, not grids/b/runs/y/../../../a/runs/x
        raise ConfigError(f"{self.shared_from}: names {text!r}, which is not a finished run (rerun the grid "
                          "that trained it, or delete this folder to train the cell here)")

    def val_indices(self) -> list[int]:
        """The validation images (per-epoch choices, retraining in defences)."""
        return self.read_json(self.split.name)["val"]

    @classmethod
    def of_checkpoint(cls, checkpoint: str | Path) -> AttackRunDir | None:
        """The attack run a checkpoint belongs to (RUN/poisoned/last, RUN/clean/best ...), if any."""
        for up in Path(checkpoint).resolve().parents[:3]:
            if (up / cls.settings_file).exists():
                return cls(up)
        return None


class ExperimentDir(RunDir):
    """`semba experiment run`: experiment.json, data/, clean/, runs/<run>/ (attack runs), tables."""

    settings_file = "experiment.json"
    kind = "experiment"

    @property
    def runs(self) -> Path:
        return self.path / "runs"

    def run(self, name: str) -> AttackRunDir:
        return AttackRunDir(self.runs / name)

    @property
    def data(self) -> Path:
        return self.path / "data"

    @property
    def clean(self) -> Path:
        """The clean models of a grid run without a shared --clean-root."""
        return self.path / "clean"

    @property
    def figures(self) -> Path:
        return self.path / "figures"

    @property
    def mssa(self) -> Path:
        return self.path / "mssa"

    @property
    def results(self) -> Path:
        return self.path / "results.json"

    @property
    def table_md(self) -> Path:
        return self.path / "table.md"

    @property
    def table_csv(self) -> Path:
        return self.path / "table.csv"

    # The grid's own figures beside its bar chart (the runner draws them, the page redraws them).
    @property
    def rate_curves(self) -> Path:
        return self.figures / CURVES

    @property
    def size_figure(self) -> Path:
        return self.figures / "sizes.png"

    @property
    def lift_size_figure(self) -> Path:
        return self.figures / "lift_sizes.png"


class BenchDir(RunDir):
    """`semba sim bench`: bench.json, trials.jsonl (one trial a line), results.json/md, strips/."""

    settings_file = "bench.json"
    kind = "bench run"
    TRIALS = "trials.jsonl"

    @property
    def trials(self) -> Path:
        return self.path / self.TRIALS

    @property
    def results(self) -> Path:
        return self.path / "results.json"

    @property
    def results_md(self) -> Path:
        return self.path / "results.md"

    def strip(self, name: str) -> Path:
        """One trial's picture strip (strips/NAME.png)."""
        return self.path / "strips" / f"{name}.png"


class EvaluationDir(RunDir):
    """`semba audit evaluate`: evaluation.json (parts finished so far), evaluation.md, one folder a part."""

    settings_file = "evaluation.json"
    kind = "defence evaluation"

    @property
    def page(self) -> Path:
        return self.path / "evaluation.md"


class BagGateDir(RunDir):
    """`semba bag gate`: gate.json, frames.jsonl (one gated frame a line), annotated/, gated/
    (the output bag), summary.json, frames.csv, scores.png."""

    settings_file = "gate.json"
    kind = "bag gate run"
    FRAMES = "frames.jsonl"

    def annotated(self, k: int) -> Path:
        return self.path / "annotated" / f"{k:05d}.png"

    @property
    def bag(self) -> Path:
        return self.path / "gated"

    @property
    def summary(self) -> Path:
        return self.path / SUMMARY

    @property
    def table(self) -> Path:
        return self.path / "frames.csv"

    @property
    def plot(self) -> Path:
        return self.path / "scores.png"


__all__ = ["AttackRunDir", "BagGateDir", "BenchDir", "EvaluationDir", "ExperimentDir", "RunDir", "TrainRunDir"]
