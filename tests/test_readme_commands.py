"""The README's commands as a user types them: each marked block runs in one temporary folder
through `semba.cli.main`, as the `semba` script calls it (smoke-sized inputs substituted as its
marker says, tests/docs_commands.py), and every line that does not run is listed with the
reason its marker gives."""

from __future__ import annotations

import shlex
import shutil
import time
from pathlib import Path

import pytest
from conftest import SHARED
from docs_commands import blocks

from semba.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
PATHS = {"cornell50": str(SHARED / "cornell50"), "jacquard": str(SHARED / "jacquard"), "weights": str(SHARED / "weights")}


def test_every_readme_block_is_marked():
    unmarked = [b.line for b in blocks(README) if not b.marker]
    assert not unmarked, f"README.md: blocks of semba commands without a readme-test marker at lines {unmarked}"
    assert all(b.marker.get("run") in ("ci", "slow") or b.marker.get("skip") for b in blocks(README))


def _run_readme(level: str, tmp_path: Path, monkeypatch, capsys) -> list[str]:
    if not SHARED.is_dir():
        pytest.skip(f"real sample data not found at {SHARED} (the README's tour reads it)")
    # The README's commands run from a clone's root: its configs read in place, its zoo copied
    # (`semba zoo add-agent --out zoo` writes into it).
    (tmp_path / "configs").symlink_to(ROOT / "configs")
    shutil.copytree(ROOT / "zoo", tmp_path / "zoo")
    monkeypatch.chdir(tmp_path)
    ran, skipped = [], []
    for b in blocks(README):
        if not b.runs(level):
            skipped += [f"line {b.line}: {c}  ({b.marker.get('skip') or 'slow: make test-slow'})" for c in b.commands]
            continue
        for cmd, why, codes in b.plan(PATHS):
            if why:
                skipped.append(f"line {b.line}: {cmd}  ({why})")
                continue
            t0 = time.perf_counter()
            try:  # in this process (one torch import), from the folder a user would be in
                code = main(shlex.split(cmd)[1:])
            except SystemExit as e:  # argparse refusing the line
                code = e.code
            out = capsys.readouterr()
            assert code in codes, f"README.md line {b.line}: `{cmd}` exited {code}\n{out.out[-1500:]}\n{out.err[-3000:]}"
            ran.append(f"{time.perf_counter() - t0:6.1f} s  {cmd}")
    with capsys.disabled():
        print("\nREADME commands run:\n  " + "\n  ".join(ran))
        print("README commands not run here:\n  " + "\n  ".join(skipped))
    return ran


def test_the_readme_tour_runs(tmp_path, monkeypatch, capsys):
    ran = _run_readme("ci", tmp_path, monkeypatch, capsys)
    assert any("semba train" in c for c in ran) and any("semba eval --run" in c for c in ran)
    assert (tmp_path / "runs" / "clean" / "eval" / "eval.json").is_file()
    assert (tmp_path / "sample.png").stat().st_size > 0


@pytest.mark.slow
def test_every_runnable_readme_command_runs(tmp_path, monkeypatch, capsys):
    ran = _run_readme("slow", tmp_path, monkeypatch, capsys)
    assert any("semba attack" in c for c in ran) and any("semba robustness" in c for c in ran)
    assert (tmp_path / "runs" / "attack" / "robustness.json").is_file()
