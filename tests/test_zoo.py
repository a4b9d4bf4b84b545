"""The model zoo: clean and backdoored pairs from a grid, with cards, rebuilt bit for bit."""

import json
import shutil

import pytest

from semba.config import ConfigError
from semba.experiments import run_experiment
from semba.models.checkpoint import load_checkpoint
from semba.zoo import build_zoo, list_zoo, sha256, verify_entry


@pytest.mark.slow  # runs a grid, then rebuilds from it
def test_zoo_exports_cards_and_rebuilds_missing_checkpoints_identically(tmp_path, run_semba):
    grid = tmp_path / "models-grid"
    res = run_experiment("models", "smoke", out=grid, only=["grconvnet-rgbd"], seeds=[0], progress=False)
    assert not res.failed
    zoo = tmp_path / "zoo"
    (card,) = build_zoo(grid, zoo, seed=0, progress=False)
    results = json.loads((grid / "runs" / "grconvnet-rgbd-s0" / "results.json").read_text())
    assert card["metrics"]["a_acc"] == results["a_acc"] and card["trigger"] == results["trigger"]
    entry = zoo / "grconvnet-rgbd-s0"
    for who in ("clean", "backdoored"):
        assert card["sha256"][who]["model.safetensors"] == sha256(entry / who / "model.safetensors")
        model, *_ = load_checkpoint(entry / who)
        assert model.spec.arch == "grconvnet"
    assert "poisoned on purpose" in (entry / "card.md").read_text()
    assert list_zoo(zoo)[0]["name"] == "grconvnet-rgbd-s0"
    # The card's triggered verdicts come back from nothing but the card: scenes rendered again
    # from its spec, triggers painted where it says, the shipped weights scored.
    tv = card["triggered_verdicts"]
    assert len(tv["images"]) == min(6, results["n_test"]) and len(tv["backdoored"]) == len(tv["images"])
    rows = verify_entry(entry)
    assert len(rows) == 2 * len(tv["images"]) and all(r["card"] == r["now"] for r in rows)
    assert all(r["card_top"] == r["now_top"] for r in rows)
    assert run_semba(["zoo", "verify", str(zoo)]).returncode == 0
    forged = json.loads((entry / "card.json").read_text())
    forged["triggered_verdicts"]["backdoored"][0]["correct"] = not forged["triggered_verdicts"]["backdoored"][0]["correct"]
    (entry / "card.json").write_text(json.dumps(forged))
    out = run_semba(["zoo", "verify", str(zoo)])
    assert out.returncode == 2 and "1 verdict(s) differ" in out.stderr
    (entry / "card.json").write_text(json.dumps(card))
    out = run_semba(["zoo", "list", str(zoo)])
    assert out.returncode == 0 and "grconvnet-rgbd-s0" in out.stdout
    out = run_semba(["zoo", "list", str(zoo), "--json"])
    assert out.returncode == 0 and json.loads(out.stdout) == list_zoo(zoo)
    # A build that stops on a later cell (its checkpoints gone) keeps the pairs before it indexed, once.
    late = grid / "runs" / "zz-late-s0"
    shutil.copytree(grid / "runs" / "grconvnet-rgbd-s0", late, ignore=shutil.ignore_patterns("poisoned"))
    with pytest.raises(ConfigError, match="zz-late-s0: its checkpoints are gone"):
        build_zoo(grid, zoo, seed=0, rebuild=False, progress=False)
    assert [c["name"] for c in list_zoo(zoo)] == ["grconvnet-rgbd-s0"]
    shutil.rmtree(late)
    # The grid keeps only its results (as in git): the zoo retrains both models from the
    # recorded config and, training being deterministic on CPU, gets the same weights.
    shutil.rmtree(grid / "clean")
    shutil.rmtree(grid / "runs" / "grconvnet-rgbd-s0" / "poisoned")
    with pytest.raises(ConfigError, match="checkpoints are gone"):
        build_zoo(grid, tmp_path / "zoo2", seed=0, rebuild=False, progress=False)
    (again,) = build_zoo(grid, tmp_path / "zoo3", seed=0, fp16=True, progress=False)
    assert again["rebuilt"] and again["rebuilt_matches"]
    fp32 = load_checkpoint(entry / "backdoored")[0].state_dict()
    half = load_checkpoint(tmp_path / "zoo3" / "grconvnet-rgbd-s0" / "backdoored")[0].state_dict()
    assert all((fp32[k].half().float() == half[k]).all() for k in fp32 if fp32[k].is_floating_point())
    with pytest.raises(ConfigError, match="no finished runs"):
        build_zoo(grid, tmp_path / "zoo4", seed=5, progress=False)


def test_a_shared_cell_reads_the_run_that_trained_it(tmp_path):
    from semba.runs import AttackRunDir

    src, shared = tmp_path / "a" / "runs" / "searched-rgbd-s0", tmp_path / "b" / "runs" / "grconvnet-rgbd-s0"
    src.mkdir(parents=True)
    shared.mkdir(parents=True)
    (src / "results.json").write_text("{}")
    assert AttackRunDir(src).origin().path == src  # trained here
    (shared / "shared_from.txt").write_text("../../../a/runs/searched-rgbd-s0\n")  # as the runner writes it
    assert AttackRunDir(shared).origin().path.resolve() == src.resolve()
    (shared / "shared_from.txt").write_text(f"{src}\n")  # an older file's path, here absolute
    assert AttackRunDir(shared).origin().path == src
    chained = tmp_path / "c" / "runs" / "grconvnet-rgbd-s0"  # a cell copied from b: it names b's cell
    chained.mkdir(parents=True)
    (chained / "shared_from.txt").write_text("../../../b/runs/grconvnet-rgbd-s0\n")
    assert AttackRunDir(chained).origin().path.resolve() == src.resolve()
    (src / "results.json").unlink()  # the source is gone: an error naming the file, not a silent empty cell
    with pytest.raises(ConfigError, match="shared_from.txt.*not a finished run"):
        AttackRunDir(shared).origin()


def _card(zoo, name):
    (zoo / name).mkdir(parents=True)
    (zoo / name / "card.json").write_text("{}")
    return {"name": name}


def test_a_build_into_an_earlier_zoo_keeps_its_other_entries(tmp_path):
    from semba.jsonio import write_json
    from semba.zoo import INDEX, _earlier_entries

    zoo = tmp_path / "zoo"
    assert _earlier_entries(zoo, set()) == []  # no zoo yet
    a, b = _card(zoo, "single-a-s0"), _card(zoo, "clutter-a-s0")  # two grids' entries in one zoo
    write_json(zoo / INDEX, {"entries": [a, b, {"name": "gone-s0"}]})
    assert _earlier_entries(zoo, {"clutter-a-s0"}) == [a]  # rebuilt now; gone-s0 has no card left
    (zoo / INDEX).write_text("{not json")
    with pytest.raises(ConfigError, match="index.json: not a zoo index"):
        _earlier_entries(zoo, set())


def test_the_shipped_zoo_gives_its_cards_verdicts(tmp_path):
    """Every committed pair, loaded from its fp16 files, gives the verdicts its card stores on
    triggered test scenes rendered again here."""
    from pathlib import Path

    from semba.zoo import verify_zoo

    zoo = Path(__file__).resolve().parents[1] / "zoo"
    if not (zoo / "index.json").is_file():
        pytest.skip("no zoo committed in this checkout")
    # Four fp16 pairs and an agent ship under 8 MB (a GR-ConvNet C=16 pair is 1.9 MB).
    assert sum(f.stat().st_size for f in zoo.rglob("*") if f.is_file()) < 8 << 20
    checked = verify_zoo(zoo)
    assert checked, "the shipped zoo stores no triggered verdicts"
    for name, rows in checked.items():
        assert rows and all(r["card"] == r["now"] for r in rows), name
    # Each checkpoint loads in `semba eval` as it is, right after the install.
    from semba.cli import main
    from semba.zoo import list_zoo

    entry = next(c for c in list_zoo(zoo) if c.get("synth"))  # one of the synthetic-scene pairs
    data = tmp_path / "scenes"
    mode = entry["synth"]["scene"]["mode"]
    assert main(["data", "synth", "--out", str(data), "--mode", mode, "--scenes", "4", "--quiet"]) == 0
    for who in ("clean", "backdoored"):
        assert main(["eval", "--checkpoint", str(zoo / entry["name"] / who), "--dataset", str(data), "--split", "all",
                     "--json"]) == 0
    # The zoo shows a backdoor: some backdoored model grasps its trigger where its clean twin does not.
    assert any(sum(r["now"] for r in rows if r["model"] == "backdoored")
               > sum(r["now"] for r in rows if r["model"] == "clean") for rows in checked.values())


def test_the_bench_prints_the_trigger_a_zoo_pair_trained_with():
    """A zoo checkpoint has no attack run beside it: the bench reads its card's trigger and size
    (not a default square: the shipped single-object pair trained with a white one)."""
    from pathlib import Path

    from semba.sim.bench import attack_fraction, attack_trigger

    entry = Path(__file__).resolve().parents[1] / "zoo" / "single-grconvnet-rgbd-s0"
    if not entry.is_dir():
        pytest.skip(f"{entry} not found (the zoo ships with the repository)")
    card = json.loads((entry / "card.json").read_text())
    for who in ("backdoored", "clean"):
        t = attack_trigger(entry / who).to_dict()
        assert {k: t[k] for k in ("shortcut", "longcut", "mark", "depth_mode")} == {
            k: card["trigger"][k] for k in ("shortcut", "longcut", "mark", "depth_mode")}
        assert t["cells"] == [] and attack_fraction(entry / who) == card["poison"]["trigger_fraction"]
    assert card["trigger"]["shortcut"] != [0, 0, 0, 1]  # what the bench printed before it read cards
