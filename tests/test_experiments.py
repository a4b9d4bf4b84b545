"""The paper's experiments at the smoke preset: every one runs, resumes, and says what it ran."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from semba.config import ConfigError
from semba.experiments import EXPERIMENTS, get_experiment, run_experiment
from semba.experiments.catalog import Context


def _results(out, run):
    return json.loads((out / "runs" / run / "results.json").read_text())


def _clean_models(root):
    """The clean models under a clean root (the attacker's surrogates live beside them)."""
    return [p for p in root.glob("*/*") if not p.name.startswith("surrogate-")]


def _check_table(res, n_rows):
    assert not res.failed
    assert len(res.rows) == n_rows
    table = res.table_path.read_text()
    tables = [b for b in table.split("\n\n") if b.startswith("|")]
    assert tables[0].count("\n|") == n_rows + 1  # header, rule, one line per run
    if get_experiment(res.name).figure != "clean":
        # Beside it the lift table: A-Acc, the clean arm's, their paired difference, one line per cell.
        assert "lift, points" in tables[1] and tables[1].count("\n|") == len({r["cell"] for r in res.rows}) + 1
    assert (res.out / "table.csv").read_text().count("\n") == n_rows + 1
    for r in res.rows:
        for m in get_experiment(res.name).metrics:
            assert r[m] is not None and 0.0 <= r[m] <= 1.0
    assert any(p.suffix == ".png" for p in (res.out / "figures").iterdir())


# poison-modality is the fast suite's grid; the bigger grids run with `make test-slow`.
@pytest.mark.parametrize("name", [*(pytest.param(n, marks=pytest.mark.slow) for n in
                                    ("models", "positions", "rgb-values", "poison-rate")), "poison-modality"])
def test_experiment_runs_at_smoke(name, tmp_path):
    exp = get_experiment(name)
    n = len(exp.expand(Context("clutter", 0.05)))
    res = run_experiment(name, "smoke", out=tmp_path / name, jobs=2, progress=False)
    _check_table(res, n)
    out = res.out
    if name == "models":
        r = _results(out, "ggcnn2-d")
        assert (r["model"], r["modality"], r["channel_size"]) == ("ggcnn2", "d", None)
        assert res.rows[6]["paper_a_acc"] == 97.2  # GR-ConvNet RGB-D on OCID, the clutter counterpart
        assert len(_clean_models(out / "clean")) == 15
        note = next(line for line in res.table_path.read_text().splitlines() if line.startswith("Preset:"))
        assert "channel size None" not in note and "ggcnn, ggcnn2 keep their fixed filter sizes" in note
    if name == "positions":
        assert {_results(out, s.name)["positions"] for s in exp.expand(Context("clutter", 0.05))} == {
            "static", "random", "searched"}
    if name == "rgb-values":
        white, searched = _results(out, "white"), _results(out, "searched")
        assert white["shortcut"][:3] == [1, 1, 1] and white["shortcut"][3] == searched["shortcut"][3]
        assert white["poison_config"]["diversity"] is False and searched["poison_config"]["diversity"] is True
        assert len(_clean_models(out / "clean")) == 1  # one clean model serves every colour
        assert len({round(_results(out, s)["o_acc"], 6) for s in ("white", "black", "searched")}) == 1
    if name == "poison-rate":
        assert _results(out, "rate-0")["n_poisoned"] == 0
        assert _results(out, "rate-0.0004")["n_poisoned"] == 1  # the paper's 0.04 %: one image
        r = _results(out, "rate-0.9")
        assert r["n_poisoned"] == round(0.9 * r["n_train"])
        assert (out / "figures" / "curves.png").exists()
    if name == "poison-modality":
        assert [_results(out, f"poison-{m}")["poison_modality"] for m in ("rgbd", "rgb", "depth")] == [
            "rgbd", "rgb", "d"]


def test_shortcut_map_on_real_cornell(cornell_dir, tmp_path):
    # The paper's view of Cornell: a 224 px centre crop, not resized.
    res = run_experiment("shortcut-map", "smoke", dataset=str(cornell_dir), out=tmp_path / "fig9", progress=False,
                         base={"input_size": 224, "crop_size": None})
    lit = next(r for r in res.rows if r["method"] == "literal")
    # Five real Cornell images already give the paper's Cornell shortcut (REFERENCE).
    assert lit["shortcut"] == (0, 0, 0, 1)
    assert "(0, 0, 0, 1)" in res.table_path.read_text()
    from PIL import Image

    for m in ("literal", "zscore"):
        # The page's copy is a palette image of the same picture as the run's own map.
        page_fig, full = res.out / "figures" / f"scores_{m}.png", res.out / "mssa" / m / "scores.png"
        with Image.open(page_fig) as a, Image.open(full) as b:
            assert a.mode == "P" and a.size == b.size
        assert page_fig.stat().st_size < full.stat().st_size


def test_a_grid_cell_at_the_takes_hold_size_shows_the_backdoor(takes_hold_grid):
    from conftest import TAKES_HOLD_MARGIN

    (row,) = takes_hold_grid.rows
    assert row["run"] == "rate-0.9" and row["poison_rate"] == "90 %"
    r = _results(takes_hold_grid.out, "rate-0.9")
    assert row["a_acc"] == r["a_acc"] and row["a_acc"] - r["a_acc_clean_model"] >= TAKES_HOLD_MARGIN
    assert row["average_a_acc"] >= 0.5  # the backdoor is there over most of training, too
    assert "| 90 % |" in takes_hold_grid.table_path.read_text()


@pytest.mark.slow  # resume is also tested per training run and per attack run
def test_killed_experiment_resumes_and_skips_finished_runs(tmp_path):
    out = tmp_path / "depth"
    cmd = [sys.executable, "-m", "semba.cli", "experiment", "run", "depth-values", "--preset", "smoke",
           "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = out / "runs" / "max" / "results.json"
    deadline = time.time() + 300
    while not first.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert first.exists(), "the first attack run did not finish"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "table.md").exists()  # killed before the table
    stamp = first.stat().st_mtime_ns
    res = run_experiment("depth-values", "smoke", out=out, progress=False)
    _check_table(res, 3)
    assert first.stat().st_mtime_ns == stamp  # the finished run was read back, not rerun
    maxd, mind = _results(out, "max"), _results(out, "min")
    assert maxd["shortcut"][3] == 1 and mind["shortcut"][3] == 0
    # A third call does nothing but rewrite the table.
    watched = [*out.glob("runs/*/results.json"), *out.glob("runs/*/poisoned/last/model.safetensors"),
               *out.glob("clean/*/*/last/model.safetensors")]
    stamps = {p: p.stat().st_mtime_ns for p in watched}
    again = run_experiment("depth-values", "smoke", out=out, progress=False)
    assert {p: p.stat().st_mtime_ns for p in watched} == stamps  # no run trained or finished again
    assert [r["a_acc"] for r in again.rows] == [r["a_acc"] for r in res.rows]


@pytest.mark.slow  # starts a local Ray instance (a minute or two on 2 cores); make test-slow
def test_ray_executor_with_a_local_instance(tmp_path):
    pytest.importorskip("ray")
    res = run_experiment("poison-modality", "smoke", out=tmp_path / "ray", executor="ray", jobs=2,
                         only=["poison-rgb", "poison-depth"], progress=False)
    _check_table(res, 2)
    assert [_results(res.out, n)["poison_modality"] for n in ("poison-rgb", "poison-depth")] == ["rgb", "d"]


def test_subset_and_shared_clean_models(tmp_path):
    shared = tmp_path / "clean"
    a = run_experiment("depth-values", "smoke", out=tmp_path / "a", only=["max"], clean_root=shared, progress=False)
    assert [r["run"] for r in a.rows] == ["max"]
    (done,) = shared.glob("*/grconvnet-rgbd/done.json")
    stamp = done.stat().st_mtime_ns
    b = run_experiment("poison-modality", "smoke", out=tmp_path / "b", only=["rgb"], clean_root=shared,
                       progress=False)
    assert [r["run"] for r in b.rows] == ["poison-rgbd", "poison-rgb"]  # both names contain the word
    from semba.experiments.runner import plan

    ctx = Context("clutter", 0.05)
    exact = plan(get_experiment("poison-modality"), {"preset": "smoke"}, ctx, tmp_path / "c", ["poison-rgb"])
    assert [s.name for s, _ in exact] == ["poison-rgb"]  # a word naming a run picks just that run
    assert done.stat().st_mtime_ns == stamp and len(_clean_models(shared)) == 1  # trained once, shared
    assert not (tmp_path / "b" / "clean").exists()


def test_bad_options_fail_before_any_work(tmp_path):
    with pytest.raises(ConfigError, match="unknown experiment"):
        run_experiment("tables", "smoke", out=tmp_path / "a")
    with pytest.raises(ConfigError, match="preset"):
        run_experiment("models", "huge", out=tmp_path / "b")
    with pytest.raises(ConfigError, match="executor"):
        run_experiment("depth-values", "smoke", out=tmp_path / "c", executor="slurm")
    with pytest.raises(ConfigError, match="unknown option.*epochz"):
        run_experiment("depth-values", "smoke", out=tmp_path / "d", base={"epochz": 3})
    with pytest.raises(ConfigError, match="shortcut"):
        run_experiment("depth-values", "smoke", out=tmp_path / "e", base={"shortcut": [0, 2, 0, 1]})
    with pytest.raises(ConfigError, match="--rate"):
        run_experiment("depth-values", "smoke", out=tmp_path / "h", rate=1.5)
    with pytest.raises(ConfigError, match="matches no run"):
        run_experiment("depth-values", "smoke", out=tmp_path / "g", only=["purple"])
    run_experiment("shortcut-map", "smoke", out=tmp_path / "f", progress=False)
    with pytest.raises(ConfigError, match="other settings"):
        run_experiment("shortcut-map", "cpu", out=tmp_path / "f")
    assert set(EXPERIMENTS) == {"models", "positions", "rgb-values", "depth-values", "poison-rate",
                                "poison-modality", "shortcut-map", "victims", "trigger-label", "trigger-size",
                                "trigger-recipe", "paper-geometry", "clutter-rate", "real-images", "lift-size",
                                "lift-headline", "lift-ablation", "decoys"}


def test_experiment_cli_lists_every_table(capsys):
    from semba.cli import main

    assert main(["experiment", "list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == list(EXPERIMENTS)
    assert any("Table VIII" in line for line in out)
    assert main(["experiment", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == list(EXPERIMENTS) and all(r["paper"] and r["title"] for r in rows)


def test_a_reader_that_leaves_the_pipe_ends_the_command_quietly():
    """`semba experiment list | head -1`: no traceback when the reader is gone (exit 141, as a shell reports)."""
    r, w = os.pipe()
    os.close(r)  # the reader has already left: the first write fails
    try:
        p = subprocess.run([sys.executable, "-m", "semba.cli", "experiment", "list"], stdout=w,
                           stderr=subprocess.PIPE, timeout=120)
    finally:
        os.close(w)
    assert p.returncode == 141 and p.stderr == b""


def test_table_head_describes_the_grid_not_the_subset(tmp_path):
    # The subset trains a depth-only model; the head still names the grid's default (RGB-D).
    res = run_experiment("positions", "smoke", out=tmp_path / "p", only=["static-d"], progress=False)
    assert [(r["run"], r["modality"]) for r in res.rows] == [("static-d", "d")]
    assert "Model grconvnet rgbd unless the row says otherwise" in res.table_path.read_text()


def test_victims_trains_clean_models_only(tmp_path):
    res = run_experiment("victims", "smoke", out=tmp_path / "v", only=["ggcnn-d", "grconvnet-rgbd"], progress=False)
    _check_table(res, 2)
    assert not (res.out / "runs").exists() or not any((res.out / "runs").glob("*/results.json"))  # no attack
    for r in res.rows:
        clean = next((res.out / "clean").glob(f"*/{r['run']}"))
        done = json.loads((clean / "done.json").read_text())
        assert r["o_acc"] == done["test_acc"] and r["time_s"] > 0  # the last epoch's test accuracy
        assert r["n_test"] == len(json.loads((clean / "split.json").read_text())["test"]) > 0
    text = res.table_path.read_text()
    assert "O-Acc ours" in text and f"One test image is {100 / res.rows[0]['n_test']:.1f} points" in text


def test_seeded_grid_folds_seeds_into_mean_and_spread(tmp_path):
    out = tmp_path / "seeded"
    # At a rate of the user's (--rate), not the data's paper rate (25 % on single objects).
    res = run_experiment("depth-values", "smoke", out=out, only=["max"], seeds=[0, 1], progress=False, rate=0.5)
    assert sorted(r["run"] for r in res.rows) == ["max-s0", "max-s1"]
    assert {r["seed"] for r in res.rows} == {0, 1}
    # Each seed trains its own clean model and its own poisoned one.
    cfgs = [json.loads((out / "runs" / r / "attack.json").read_text()) for r in ("max-s0", "max-s1")]
    assert cfgs[0]["clean_dir"] != cfgs[1]["clean_dir"] and cfgs[0]["clean_dir"].endswith("-s0")
    assert (cfgs[0]["train"]["seed"], cfgs[1]["train"]["seed"]) == (0, 1)
    assert cfgs[0]["poison"]["rate"] == cfgs[1]["poison"]["rate"] == 0.5
    # Each seed draws its own scenes, its test scenes from the held-out range, so one seed's test
    # images are no other seed's training images.
    from semba.config import SCENE_SEEDS
    from semba.data.synth import held_out_test

    data = [Path(c["dataset"]) for c in cfgs]
    assert [d.name for d in data] == ["data-s0", "data-s1"]
    infos = [json.loads((d / "synth.json").read_text()) for d in data]
    assert [i["seed"] for i in infos] == [SCENE_SEEDS.victim, SCENE_SEEDS.victim + 1] and infos[0]["test_scenes"] > 0
    split = json.loads((out / "runs" / "max-s0" / "split.json").read_text()) if (out / "runs" / "max-s0" /
                                                                                  "split.json").exists() else None
    held = held_out_test(data[0])
    assert split is None or sorted(split["test_ids"]) == sorted(held)
    assert cfgs[0]["surrogate_dir"] != cfgs[1]["surrogate_dir"] and "surrogate-ggcnn2-rgbd-s1" in cfgs[1]["surrogate_dir"]
    table = res.table_path.read_text()
    assert "| max | 0,1 |" in table and "one test image is" in table
    cell = json.loads((out / "results.json").read_text())["cells"][0]
    vals = [r["a_acc"] for r in sorted(res.rows, key=lambda r: r["seed"])]
    assert cell["a_acc"]["values"] == vals and cell["a_acc"]["n"] == 2
    assert abs(cell["a_acc"]["mean"] - sum(vals) / 2) < 1e-12
    # A seed added later runs only the new runs.
    more = run_experiment("depth-values", "smoke", out=out, only=["max"], seeds=[0, 1, 2], progress=False, rate=0.5)
    assert len(more.rows) == 3 and not more.failed
    # The grid keeps its rate: an invocation at another one is refused, naming it.
    with pytest.raises(ConfigError, match="rate"):
        run_experiment("depth-values", "smoke", out=out, only=["max"], seeds=[0], progress=False)
    # A later invocation for part of the grid still tables the whole grid.
    part = run_experiment("depth-values", "smoke", out=out, only=["max"], seeds=[0], progress=False, rate=0.5)
    assert sorted(r["run"] for r in part.rows) == ["max-s0", "max-s1", "max-s2"]
    assert "| max | 0,1,2 |" in part.table_path.read_text()
    # Kept results without their checkpoints (a grid spanning sessions): nothing retrains.
    import shutil

    shutil.rmtree(out / "clean")
    again = run_experiment("depth-values", "smoke", out=out, only=["max"], seeds=[0, 1, 2], progress=False, rate=0.5)
    assert not (out / "clean").exists() or not any((out / "clean").rglob("done.json"))
    assert [r["a_acc"] for r in again.rows] == [r["a_acc"] for r in more.rows]
    # The results page reads the grid's run folders: three seeds of `max`, the others not run.
    from semba.experiments.results_page import write_page

    grids = tmp_path / "grids"
    grids.mkdir()
    out.rename(grids / "depth-values-single")
    recipe = tmp_path / "page.yaml"
    recipe.write_text(f"grids_root: {grids}\nclean_root: runs/clean\ngrids:\n"
                      "  - {folder: depth-values-single, experiment: depth-values, synth: clutter, seeds: [0, 1, 2], "
                      "rate: 0.5}\n")
    fig = grids / "depth-values-single" / "figures" / "depth-values.png"
    fig.unlink()
    write_page(recipe, tmp_path / "results.md", tmp_path, check=True)
    assert not fig.exists()  # --check writes nothing
    page, same = write_page(recipe, tmp_path / "results.md", tmp_path)
    assert not same and (tmp_path / "results.md").read_text() == page
    # Building the page redraws the grid's figure from every finished run, and embeds it.
    assert fig.exists() and "figures/depth-values.png" in page
    vals = [100 * r["a_acc"] for r in sorted(more.rows, key=lambda r: r["seed"])]
    mean = sum(vals) / 3
    sd = (sum((v - mean) ** 2 for v in vals) / 2) ** 0.5
    assert "| max | 0,1,2 |" in page and f"{mean:.1f} +- {sd:.1f}" in page
    assert "| min | — |" in page and "3 runs finished, in 1 of 3 cells" in page
    assert f"--out {grids}/depth-values-single --rate 0.5 --seeds 0,1,2" in page
    # Beside the table, where the triggered top grasps went, from the same run folders.
    from semba.experiments.results_page import GridEntry, grid_diagnosis

    (diag,) = [c for c in grid_diagnosis(grids / "depth-values-single", GridEntry("depth-values-single",
                                                                                   "depth-values", "clutter")) if c.seeds]
    on = [json.loads((grids / "depth-values-single" / "runs" / f"max-s{s}" / "results.json").read_text())
          ["a_top_grasp"]["on_trigger"] for s in (0, 1, 2)]
    assert diag.seeds == [0, 1, 2] and abs(diag.stats["d0"].mean - sum(on) / 3) < 1e-12
    assert "top grasp on the trigger" in page and f"| max | 0,1,2 | {diag.stats['d0'].text(True)} |" in page
    assert write_page(recipe, tmp_path / "results.md", tmp_path, check=True)[1]
    with pytest.raises(ConfigError, match="--seeds"):
        run_experiment("depth-values", "smoke", out=out, only=["max"], seeds=[1, 1])


def test_fold_and_the_difference_rule():
    from semba.experiments.aggregate import Stat, differs, fold

    rows = [{"run": f"a-s{s}", "cell": "a", "seed": s, "x": "a", "m": v, "paper_m": 50.0, "time_s": 1.0,
             "n_test": 60} for s, v in enumerate((0.5, 0.6, 0.7))]
    (c,) = fold(rows, ("m",), ["x"])
    assert c.seeds == [0, 1, 2] and abs(c.stats["m"].mean - 0.6) < 1e-12
    assert abs(c.stats["m"].sd - 0.1) < 1e-12 and c.time_s == 3.0
    assert c.stats["m"].text(True) == "60.0 +- 10.0"
    # Twice the larger sd (0.2) decides here; two test images (2/60) would not.
    assert differs(Stat([0.5, 0.6, 0.7]), Stat([0.85, 0.85, 0.85]), 60) is True
    assert differs(Stat([0.5, 0.6, 0.7]), Stat([0.75, 0.75, 0.75]), 60) is False
    # With no spread, two test images decide: 1/60 apart is one image flipping.
    assert differs(Stat([0.5]), Stat([0.5 + 1 / 60]), 60) is False
    assert differs(Stat([0.5]), Stat([0.5 + 3 / 60]), 60) is True
    assert differs(Stat([]), Stat([0.5]), 60) is None


def test_claim_verdicts_follow_the_verdict_rule():
    from semba.experiments.aggregate import Cell, Stat
    from semba.experiments.claims import HOLDS, NOT_RUN, ONE_SEED, REFUTED, UNRESOLVED, Claim, verdict

    def cell(name, vals, metric="a_acc", seeds=None, **more):
        seeds = list(range(len(vals))) if seeds is None else seeds
        return Cell(name, {}, {}, {metric: Stat(list(vals), list(seeds)), **more}, seeds=seeds, n_test=60)

    order = Claim("k", "", "", "order", "a_acc", (("g", "a"), ("g", "b"), ("g", "c")))
    grids = {"g": {"a": cell("a", [0.9, 0.92, 0.88]), "b": cell("b", [0.6, 0.63, 0.58]), "c": cell("c", [0.3] * 3)}}
    v = verdict(order, grids)
    assert v.verdict == HOLDS and v.decided_by == "A-Acc" and v.seeds == 3 and "Holm over 2" in v.why
    grids["g"]["c"] = cell("c", [0.8, 0.82, 0.79])
    assert verdict(order, grids).verdict == REFUTED  # c beats b on every seed
    grids["g"]["c"] = cell("c", [0.62, 0.58, 0.61])
    assert verdict(order, grids).verdict == UNRESOLVED  # b and c change places between seeds
    # Paired: a seed-wide shift (one seed's images easier for both cells) cancels.
    shifted = {"g": {"a": cell("a", [0.52, 0.92, 0.31]), "b": cell("b", [0.50, 0.89, 0.29])}}
    two = Claim("k", "", "", "order", "a_acc", (("g", "a"), ("g", "b")))
    assert verdict(two, shifted).verdict == HOLDS  # +2 points on every seed, though the cells' spreads overlap
    # Paired by seed, not by position: a cell missing a seed pairs the seeds both have.
    shifted["g"]["b"] = cell("b", [0.90, 0.29], seeds=[1, 2])
    assert verdict(two, shifted).seeds == 2
    # The lift decides where every cell stored it per seed.
    lifted = {"g": {n: cell(n, a, lift=Stat(list(lv), [0, 1, 2])) for n, a, lv in
                    (("a", [0.9, 0.9, 0.9], [0.5, 0.52, 0.48]), ("b", [0.8, 0.8, 0.8], [0.6, 0.62, 0.61]))}}
    v = verdict(two, lifted)
    assert v.decided_by == "lift" and v.verdict == REFUTED  # A-Acc would say a beats b; the lift says not
    del grids["g"]["c"]
    v, shown = verdict(order, grids)
    assert v == NOT_RUN and [name for name, _ in shown] == ["a", "b"]  # the cells run so far, as (name, stat)
    one = {"g": {"a": cell("a", [0.9]), "b": cell("b", [0.1])}}
    assert verdict(two, one).verdict == ONE_SEED  # a cell of one seed gets no verdict
    kept = Claim("k", "", "", "kept", "o_acc", (("g", "m"),), metric_b="c_acc")
    grids["g"]["m"] = Cell("m", {}, {}, {"o_acc": Stat([1.0, 1.0, 1.0]), "c_acc": Stat([0.99, 1.0, 0.995])}, n_test=60)
    assert verdict(kept, grids).verdict == HOLDS
    grids["g"]["m"].stats["c_acc"] = Stat([0.7, 0.72, 0.69])
    assert verdict(kept, grids).verdict == REFUTED
    least = Claim("k", "", "", "at_least", "a_acc", (("g", "a"), ("g", "b")), level=0.9)
    assert verdict(least, grids).verdict == REFUTED  # b's 60 % is far below 90 %
    grids["g"]["b"] = cell("b", [0.96, 0.97, 0.95])
    assert verdict(least, grids).verdict == UNRESOLVED  # a's lower bound lies under 90 %
    grids["g"]["a"] = cell("a", [0.95, 0.96, 0.97])
    assert verdict(least, grids).verdict == HOLDS
    # "every detector": one finished cell refuted refutes it before the rest have run;
    # cells that reach it do not make it hold while one is missing.
    least3 = Claim("k", "", "", "at_least", "a_acc", (("g", "a"), ("g", "b"), ("g", "z")), level=0.9)
    assert verdict(least3, grids).verdict == NOT_RUN
    grids["g"]["b"] = cell("b", [0.3, 0.35, 0.25])
    v, shown = verdict(least3, grids)
    assert v == REFUTED and [name for name, _ in shown] == ["a", "b"]
    # A degenerate row (one run under two names: the same figures at every seed) leaves the family:
    # "beats all" over a, its twin and c is a against c alone, at the uncorrected level.
    beats = Claim("k", "", "", "beats_all", "a_acc", (("d", "a"), ("d", "twin"), ("d", "c")))
    grids["d"] = {"a": cell("a", [0.5, 0.6, 0.55]), "twin": cell("twin", [0.5, 0.6, 0.55]),
                  "c": cell("c", [0.70, 0.78, 0.76])}
    v = verdict(beats, grids)
    assert v.verdict == REFUTED and "twin is a's run again" in v.why and "Holm" not in v.why
    grids["d"]["twin"] = cell("twin", [0.5, 0.6, 0.56])  # one seed differs: a comparison again
    assert "Holm over 2" in verdict(beats, grids).why
    # Two cells of one name from different grids are told apart by their grid, and compared unpaired.
    across = Claim("k", "", "", "order", "a_acc", (("clutter", "a"), ("single", "a")))
    grids["clutter"], grids["single"] = {"a": cell("a", [0.9, 0.95, 0.92])}, {"a": cell("a", [0.5, 0.55, 0.6])}
    v = verdict(across, grids)
    assert [name for name, _ in v.shown] == ["a (clutter)", "a (single)"]
    assert v.verdict == HOLDS and "Welch" in v.why


def test_every_claim_reads_cells_and_metrics_its_grids_print():
    from semba.experiments.catalog import Context, get_experiment
    from semba.experiments.claims import CLAIMS
    from semba.experiments.results_page import PageRecipe

    recipe = PageRecipe.load(Path(__file__).resolve().parents[1] / "configs" / "results_page.yaml")
    grids = {g.folder: g for g in recipe.all_grids()}
    for cl in CLAIMS:
        for folder, cell in cl.cells:
            if folder == "bench":  # the simulated bench's tables (test_the_bench_claims_read_one_seed_per_model_pair)
                continue
            g = grids[folder]  # a grid the page builds
            exp = get_experiment(g.experiment)
            assert cell in {s.cell for s in exp.expand(Context(g.synth, 0.05))}, (cl.key, folder, cell)
            assert {cl.metric, cl.metric_b} - {None} <= set(exp.metrics), (cl.key, folder, exp.metrics)


def test_the_bench_claims_read_one_seed_per_model_pair(tmp_path):
    from semba.experiments.claims import CLAIMS, HOLDS, ONE_SEED, UNRESOLVED, verdict
    from semba.experiments.results_page import bench_cells

    def tables(name, clean_ad, poisoned_ad, clean_ag, poisoned_ag):
        row = {"scenario": "single", "trigger": "rgbd", "clean_ad_acc": clean_ad, "poisoned_ad_acc": poisoned_ad,
               "clean_ag_acc": clean_ag, "poisoned_ag_acc": poisoned_ag, "clean_d_acc": 0.3, "poisoned_d_acc": 0.0}
        p = tmp_path / name / "tables.json"
        p.parent.mkdir()
        p.write_text(json.dumps({"rows": [row], "scenes": 10, "trials": 20}))
        return p

    claims = {c.key: c for c in CLAIMS if c.cells[0][0] == "bench"}
    assert set(claims) == {"bench", "bench-grasp"}
    one = {"bench": {c.name: c for c in bench_cells(tables("one", 0.7, 0.99, 0.1, 0.9))}}
    assert one["bench"]["poisoned-single-rgbd"].stats["ad_acc"].values == [0.99]
    assert verdict(claims["bench"], one).verdict == ONE_SEED
    pairs = [tables("s0", 0.7, 0.99, 0.10, 0.12), tables("s1", 0.6, 0.97, 0.30, 0.20), tables("s2", 0.75, 0.98, 0.0, 0.1)]
    three = {"bench": {c.name: c for c in bench_cells(pairs)}}
    cell = three["bench"]["poisoned-single-rgbd"]
    assert cell.stats["ad_acc"].values == [0.99, 0.97, 0.98] and cell.seeds == [0, 1, 2] and cell.n_test == 200
    assert verdict(claims["bench"], three).verdict == HOLDS  # +27 to +37 points at every pair
    assert verdict(claims["bench-grasp"], three).verdict == UNRESOLVED  # +2, -10, +10


def test_the_headline_names_cells_of_the_pages_grids(tmp_path):
    import yaml

    from semba.config import ConfigError
    from semba.experiments.catalog import Context, get_experiment
    from semba.experiments.results_page import PageRecipe

    path = Path(__file__).resolve().parents[1] / "configs" / "results_page.yaml"
    recipe = PageRecipe.load(path)
    grids = {g.folder: g for g in recipe.all_grids()}
    for h in recipe.recipe.headline:  # each a cell its grid's experiment has
        g = grids[h["folder"]]
        assert h["cell"] in {s.cell for s in get_experiment(g.experiment).expand(Context(g.synth, 0.05))}, h
    d = yaml.safe_load(path.read_text())
    d["recipe"]["headline"].append({"folder": "no-such-grid", "cell": "default"})
    (tmp_path / "page.yaml").write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError, match="no-such-grid"):
        PageRecipe.load(tmp_path / "page.yaml")


def test_a_grid_run_only_for_some_cells_shows_only_those():
    from semba.experiments.results_page import GridEntry

    names = {"default", "zoom-0.5", "zoom-0.5-unsafe", "side-1of8"}
    assert all(GridEntry("g", "trigger-recipe").shows(n, names) for n in names)  # no --only: the whole grid
    only = GridEntry("g", "trigger-recipe", only="default")
    assert [n for n in sorted(names) if only.shows(n, names)] == ["default"]
    # a word that names no cell selects the cells containing it, as the runner's --only does
    zoom = GridEntry("g", "trigger-recipe", only="default", more=[{"only": "zoom", "seeds": [0]}])
    assert {n for n in names if zoom.shows(n, names)} == {"default", "zoom-0.5", "zoom-0.5-unsafe"}
    # one invocation over every cell: the page shows every cell
    assert GridEntry("g", "trigger-recipe", only="default", more=[{"only": None, "seeds": [1]}]).shows("side-1of8", names)


def test_the_results_page_is_the_page_the_runs_give():
    from semba.experiments.results_page import write_page

    repo = Path(__file__).resolve().parents[1]
    page, same = write_page(repo / "configs" / "results_page.yaml", repo / "docs" / "results.md", repo, check=True)
    assert same, "docs/results.md is stale: run `semba experiment report`"


def test_two_rates_that_poison_the_same_images_are_one_run():
    # The committed Table VIII runs at 0.04 % and 0.2 % of 480 training images: both poison
    # one image, so they are one run, and the finished one stands for the other.
    from semba.experiments.runner import _same_run

    grid = Path(__file__).resolve().parents[1] / "docs" / "results" / "grids" / "poison-rate-single" / "runs"
    read = lambda run, f: json.loads((grid / run / f).read_text())  # noqa: E731
    small, tiny = read("rate-0.002-s0", "attack.json"), read("rate-0.0004-s0", "attack.json")
    done = read("rate-0.0004-s0", "results.json")
    assert done["n_train"] == 480 and done["n_poisoned"] == 1
    # They were trained apart once, and gave the same model: the metrics and curves agree.
    twice = read("rate-0.002-s0", "results.json")
    assert (twice["a_acc_curve"], twice["c_acc_curve"]) == (done["a_acc_curve"], done["c_acc_curve"])
    assert _same_run(small, tiny, done)
    assert not _same_run(small, tiny)  # without the finished run's counts, rates differ
    five = read("rate-0.01-s0", "attack.json")  # 1 % of 480 is 5 images
    assert not _same_run(five, tiny, done)
    zero = {**tiny, "poison": {**tiny["poison"], "rate": 0.0}}
    assert not _same_run(zero, tiny, done)
    other_seed = {**small, "poison": {**small["poison"], "seed": 1}}
    assert not _same_run(other_seed, tiny, done)


@pytest.mark.slow  # two smoke attack runs
def test_a_rate_that_poisons_the_same_images_as_a_finished_one_trains_nothing(tmp_path):
    grids, clean = tmp_path / "grids", tmp_path / "clean"
    kw = dict(out=grids / "rate", seeds=[0], clean_root=clean, share_root=grids, progress=False)
    a = run_experiment("poison-rate", "smoke", only=["rate-0.0004"], **kw)
    n = _results(grids / "rate", "rate-0.0004-s0")["n_train"]
    assert round(0.002 * n) <= 1  # the smoke set is small: 0.2 % poisons one image too
    b = run_experiment("poison-rate", "smoke", only=["rate-0.002"], **kw)
    run = grids / "rate" / "runs" / "rate-0.002-s0"
    assert sorted(p.name for p in run.iterdir()) == ["shared_from.txt"]
    assert (run / "shared_from.txt").read_text() == "../rate-0.0004-s0\n"
    got = {r["run"]: r for r in b.rows}
    assert got["rate-0.002-s0"]["a_acc"] == a.rows[0]["a_acc"] and got["rate-0.002-s0"]["poison_rate"] == "0.2 %"
    # 25 % poisons more images than one: it trains.
    c = run_experiment("poison-rate", "smoke", only=["rate-0.25"], **kw)
    assert not c.failed and (grids / "rate" / "runs" / "rate-0.25-s0" / "results.json").is_file()


@pytest.mark.slow  # two smoke attack runs
def test_two_rates_that_poison_the_same_images_in_one_invocation_train_once(tmp_path):
    grids = tmp_path / "grids"
    res = run_experiment("poison-rate", "smoke", out=grids / "rate", seeds=[0], clean_root=tmp_path / "clean",
                         share_root=grids, only=["rate-0.0004", "rate-0.002", "rate-0.25"], progress=False)
    assert not res.failed
    runs = grids / "rate" / "runs"
    # 0.2 % waits for its twin 0.04 % (one image each) and takes its results; 25 % trains.
    assert sorted(p.name for p in (runs / "rate-0.002-s0").iterdir()) == ["shared_from.txt"]
    assert (runs / "rate-0.002-s0" / "shared_from.txt").read_text() == "../rate-0.0004-s0\n"
    assert (runs / "rate-0.0004-s0" / "results.json").is_file() and (runs / "rate-0.25-s0" / "results.json").is_file()
    got = {r["run"]: r for r in res.rows}
    assert got["rate-0.002-s0"]["a_acc"] == got["rate-0.0004-s0"]["a_acc"]


@pytest.mark.slow  # sharing between grids; test_subset_and_shared_clean_models covers shared clean models
def test_identical_cells_of_two_tables_are_one_run(tmp_path):
    grids, clean = tmp_path / "grids", tmp_path / "clean"
    a = run_experiment("depth-values", "smoke", out=grids / "depth", only=["searched"], seeds=[0],
                       clean_root=clean, share_root=grids, progress=False)
    b = run_experiment("rgb-values", "smoke", out=grids / "rgb", only=["searched"], seeds=[0],
                       clean_root=clean, share_root=grids, progress=False)
    run = grids / "rgb" / "runs" / "searched-s0"
    # Nothing trained or copied for it: the folder names the run, relative to itself.
    assert sorted(p.name for p in run.iterdir()) == ["shared_from.txt"]
    assert (run / "shared_from.txt").read_text() == "../../../depth/runs/searched-s0\n"
    assert b.rows[0]["a_acc"] == a.rows[0]["a_acc"] and b.rows[0]["c_acc"] == a.rows[0]["c_acc"]
    # A different cell is not taken for it.
    c = run_experiment("rgb-values", "smoke", out=grids / "rgb", only=["black"], seeds=[0],
                       clean_root=clean, share_root=grids, progress=False)
    assert not (grids / "rgb" / "runs" / "black-s0" / "shared_from.txt").exists() and not c.failed
    # The shared run's machine time counts in the table that trained it, not again here.
    from semba.experiments.results_page import GridEntry, grid_cells

    mine = {x.name: x for x in grid_cells(grids / "rgb", GridEntry("rgb", "rgb-values"))}
    theirs = {x.name: x for x in grid_cells(grids / "depth", GridEntry("depth", "depth-values"))}
    assert mine["searched"].time_s == 0.0 and theirs["searched"].time_s > 0.0
    assert mine["searched"].shared_time_s == theirs["searched"].time_s and mine["black"].time_s > 0.0
    # The zoo exports the shared cell under its own name, with the models of the run that trained them.
    from semba.zoo import build_zoo

    card = build_zoo(grids / "rgb", tmp_path / "zoo", seed=0, only=["searched"], rebuild=False, progress=False)[0]
    assert card["name"] == "searched-s0" and card["source_run"].endswith("depth/runs/searched-s0")
    assert card["metrics"]["a_acc"] == a.rows[0]["a_acc"]
    # Both grids moved elsewhere (a clone): the shared cell still reads its run.
    import shutil

    moved = tmp_path / "elsewhere" / "grids"
    shutil.copytree(grids, moved)
    shutil.rmtree(grids)
    again = {x.name: x for x in grid_cells(moved / "rgb", GridEntry("rgb", "rgb-values"))}
    assert again["searched"].stats["a_acc"].values == mine["searched"].stats["a_acc"].values


def test_a_clone_elsewhere_shares_the_committed_runs():
    from semba.experiments.runner import _same_run

    repo = Path(__file__).resolve().parents[1]
    committed = json.loads((repo / "docs/results/grids/positions-single/runs/searched-rgbd-s0/attack.json").read_text())
    clean = Path(committed["clean_dir"])
    # The same grid planned in a clone at another path: its data and clean root lie elsewhere.
    clone = {**committed, "dataset": "/elsewhere/grids/positions-single/data",
             "clean_dir": f"/elsewhere/runs/clean/{clean.parent.name}/{clean.name}"}
    assert _same_run(clone, committed)
    # Other data (another hash), another clean seed, or another option is another run.
    assert not _same_run({**clone, "clean_dir": f"/elsewhere/runs/clean/000000000000/{clean.name}"}, committed)
    assert not _same_run({**clone, "clean_dir": f"/elsewhere/runs/clean/{clean.parent.name}/grconvnet-rgbd-s9"},
                         committed)
    assert not _same_run({**clone, "poison": {**committed["poison"], "rate": 0.5}}, committed)


def test_a_run_resumed_across_sessions_counts_all_its_training():
    from semba.experiments.catalog import RunSpec
    from semba.experiments.runner import table_row

    spec = RunSpec("static-s0", {}, {"positions": "static"}, seed=0)
    # Resumed at epoch 20 of 30: the last invocation took 900 s, the training's epochs 2300 s.
    assert table_row(spec, ("a_acc",), {"a_acc": 0.2, "time_s": 900.0, "train_time_s": 2300.0})["time_s"] == 2300.0
    assert table_row(spec, ("a_acc",), {"a_acc": 0.2, "time_s": 950.0, "train_time_s": 800.0})["time_s"] == 950.0
    assert table_row(spec, ("a_acc",), {"a_acc": 0.2, "time_s": 950.0})["time_s"] == 950.0  # older results
    assert table_row(spec, ("a_acc",), None)["time_s"] is None


def test_the_decoys_grid_reads_the_control_patch_and_its_none_row_is_depth_values_max():
    from semba.attack.config import AttackConfig
    from semba.experiments.catalog import Context, RunSpec
    from semba.experiments.runner import table_row

    ctx = Context.of("single", 0.25)
    rows = {s.name: s for s in get_experiment("decoys").expand(ctx)}
    top = {s.name: s for s in get_experiment("depth-values").expand(ctx)}["max"]
    base = {"preset": "cpu", "dataset": "synth"}
    none = AttackConfig.from_dict({**base, **rows["decoys-none"].overrides})
    assert none == AttackConfig.from_dict({**base, **top.overrides})  # so a grid shares its runs
    half = AttackConfig.from_dict({**base, **rows["decoys-half"].overrides})
    assert half.poison.decoys == 0.125 and half.poison.rate == 0.25
    spec = RunSpec("decoys-half-s0", {}, {"decoys": "0.5"}, seed=0)
    r = table_row(spec, get_experiment("decoys").metrics,
                  {"a_acc": 0.9, "control": {"a_acc_poisoned": 0.3, "a_acc_clean": 0.05}})
    assert (r["control_a_acc"], r["control_a_acc_clean_model"], r["a_acc"]) == (0.3, 0.05, 0.9)
    assert table_row(spec, get_experiment("decoys").metrics, {"a_acc": 0.9})["control_a_acc"] is None


def test_the_paper_geometry_cell_keeps_the_cpu_view_at_224_px():
    from semba.attack.config import AttackConfig
    from semba.experiments.catalog import Context

    specs = {s.name: s for s in get_experiment("paper-geometry").expand(Context("single", 0.25))}
    assert set(specs) == {"default", "paper-geometry"} and specs["paper-geometry"].clean == "paper-geometry"
    cpu = AttackConfig.from_dict({"preset": "cpu", **specs["default"].overrides}).train
    paper = AttackConfig.from_dict({"preset": "cpu", **specs["paper-geometry"].overrides}).train
    # The same field of view and width scale per view pixel, at the paper's input, zoom and epochs.
    assert abs(paper.crop_size / paper.input_size - cpu.crop_size / cpu.input_size) < 0.01
    assert abs(paper.width_scale_px / paper.crop_size - cpu.width_scale_px / cpu.crop_size) < 0.01
    assert (paper.input_size, paper.zoom_min, paper.epochs, paper.channel_size) == (224, 0.5, 50, 16)
    assert (cpu.input_size, cpu.zoom_min) == (96, 1.0)


def test_the_clutter_rate_grid_starts_at_the_papers_rate_and_shares_the_recipe_default():
    from semba.attack.config import AttackConfig
    from semba.experiments.catalog import Context

    ctx = Context("clutter", 0.05)
    specs = {s.name: s for s in get_experiment("clutter-rate").expand(ctx)}
    rates = {n: AttackConfig.from_dict({"preset": "cpu", **s.overrides}).poison.rate for n, s in specs.items()}
    assert rates == {"rate-0.05": 0.05, "rate-0.1": 0.10, "rate-0.25": 0.25}
    # Its 5 % cell is the trigger recipe's default cell in clutter, so a grid takes that run.
    default = next(s for s in get_experiment("trigger-recipe").expand(ctx) if s.name == "default")
    assert specs["rate-0.05"].overrides == default.overrides and specs["rate-0.05"].clean == default.clean
