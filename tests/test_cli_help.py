"""`semba ... --help` as a user reads it, and every command the README and the results page
quote, parsed by today's CLI."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

import pytest
from docs_commands import quoted_commands

from semba.cli import build_parser
from semba.cli_common import ALIASES, EXAMPLES, subcommands
from semba.data.sample import FORMAT_HELP

ROOT = Path(__file__).resolve().parents[1]


def _options(p: argparse.ArgumentParser):
    return [a for a in p._actions if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))]


def _commands():
    return list(subcommands(build_parser()))


def test_every_command_has_a_description_and_an_example():
    bare = [" ".join(w) for w, p, _ in _commands() if not p.description or not p.epilog]
    assert not bare, f"commands without a description or an example: {bare}"
    leaves = {" ".join(w) for w, p, _ in _commands()
              if not any(isinstance(a, argparse._SubParsersAction) for a in p._actions)}
    assert leaves - set(EXAMPLES) == set(), f"commands without an entry in cli_common.EXAMPLES: {leaves - set(EXAMPLES)}"
    assert set(EXAMPLES) - leaves == set(), f"examples of commands that do not exist: {set(EXAMPLES) - leaves}"


def test_every_commands_help_renders():
    # argparse formats help with %: one bare "25 %" in a field's help made `--help` a traceback.
    broken = []
    for words, p, _ in _commands():
        try:
            text = p.format_help()
        except (TypeError, ValueError, KeyError) as e:
            broken.append(f"{' '.join(words)}: {e}")
            continue
        assert "%%" not in text, f"{' '.join(words)} shows a doubled %"
    assert not broken, f"--help fails for: {broken}"


def test_every_option_has_help_and_hidden_ones_are_declared_aliases():
    missing, hidden = [], []
    for words, p, _ in _commands():
        for a in _options(p):
            name = a.option_strings[-1] if a.option_strings else a.dest
            if a.help == argparse.SUPPRESS:
                hidden.append((" ".join(words), name))
            elif not a.help:
                missing.append(f"{' '.join(words)} {name}")
    assert not missing, f"options without help: {missing}"
    assert set(hidden) == set(ALIASES), "hidden options must be the declared old spellings"


def test_each_example_parses_to_its_own_command():
    ap = build_parser()
    for key, example in EXAMPLES.items():
        words = shlex.split(example)
        assert words[0] == "semba" and " ".join(words[1:1 + len(key.split())]) == key, example
        ns = ap.parse_args(words[1:])
        assert callable(ns.fn), example


def test_one_meaning_per_shared_option():
    helps: dict[str, set[str]] = {}
    for _, p, _ in _commands():
        for a in _options(p):
            for s in a.option_strings:
                if s in ("--format", "--json", "--quiet", "--layout") and a.help != argparse.SUPPRESS:
                    helps.setdefault(s, set()).add(a.help.split(" (default")[0])
                if s == "--input-format":  # poison's, for the release its --format keeps the old meaning
                    helps.setdefault("--format", set()).add(a.help)
    # --format is the input's format everywhere (an output's layout is --layout).
    assert helps["--format"] == {FORMAT_HELP}, helps["--format"]
    assert len(helps["--json"]) == 1 and len(helps["--quiet"]) == 1 and len(helps["--layout"]) == 1


def test_old_spellings_still_parse(capsys):
    ap = build_parser()
    old = ap.parse_args(["data", "synth", "--out", "x", "--format", "jacquard"])
    new = ap.parse_args(["data", "synth", "--out", "x", "--layout", "jacquard"])
    assert old.layout == new.layout == "jacquard"
    ns = ap.parse_args(["poison", "--dataset", "d", "--out", "o", "--input-format", "cornell", "--layout", "jacquard"])
    assert (ns.format, ns.layout) == ("cornell", "jacquard")
    # poison's --format was the written layout; for one release it still is, with a notice.
    assert ap.parse_args(["poison", "--dataset", "d", "--out", "o", "--format", "jacquard"]).layout == "jacquard"
    assert "--layout now" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ap.parse_args(["data", "synth", "--out", "x", "--layout", "no-such-layout"])


def test_poison_and_mssa_default_to_the_cpu_preset_view():
    from semba.settings import load_preset

    cpu = load_preset("cpu")["train"]
    ap = build_parser()
    for argv in (["poison", "--dataset", "d", "--out", "o"], ["mssa", "--dataset", "d"]):
        ns = ap.parse_args(argv)
        assert (ns.input_size, ns.crop_size) == (cpu["input_size"], cpu["crop_size"]), argv
    assert ap.parse_args(["poison", "--dataset", "d", "--out", "o"]).zoom_min == cpu["zoom_min"]


# -- commands quoted in the docs ----------------------------------------------------------------
@pytest.mark.parametrize("doc", ["README.md", "docs/results.md"])
def test_every_quoted_command_parses_with_todays_cli(doc, capsys):
    cmds = quoted_commands((ROOT / doc).read_text())
    assert len(cmds) >= 10, f"{doc}: found only {len(cmds)} semba commands; has the layout changed?"
    ap = build_parser()
    bad = []
    for c in cmds:
        try:
            ap.parse_args(shlex.split(c)[1:])
        except SystemExit:
            bad.append(f"{c}\n    {capsys.readouterr().err.strip().splitlines()[-1]}")
    assert not bad, f"{doc}: commands today's CLI refuses:\n" + "\n".join(bad)


def test_the_quoted_command_reader_finds_what_a_block_holds():
    text = "x\n```bash\nsemba data info d   # counts\nsemba eval --run r \\\n  --dataset d\nmake demo\n" \
           "semba audit evaluate --attack-run R --out D --clean-models A...\n```\n`semba not-in-a-block`\n"
    assert quoted_commands(text) == ["semba data info d", "semba eval --run r --dataset d",
                                     "semba audit evaluate --attack-run R --out D --clean-models A"]


def test_a_commands_subject_takes_the_shared_option_or_its_position(tmp_path):
    """`semba data info DIR` and `semba data info --dataset DIR` are one command; neither or
    two different ones is refused with the option named (exit 2)."""
    from semba.cli import build_parser

    p = build_parser()
    for argv in (["data", "info", "d1"], ["data", "info", "--dataset", "d1"], ["data", "info", "d1", "--dataset", "d1"]):
        a = p.parse_args(argv)
        assert a.dataset == "d1" and not hasattr(a, "dataset_positional")
    assert p.parse_args(["audit", "model", "--checkpoint", "ck", "--dataset", "d", "--reference", "r",
                         "--out", "o"]).checkpoint == "ck"
    assert p.parse_args(["defend", "prune", "ck", "--dataset", "d", "--out", "o"]).checkpoint == "ck"
    for argv in (["data", "info"], ["data", "info", "d1", "--dataset", "d2"]):
        with pytest.raises(SystemExit) as e:
            p.parse_args(argv)
        assert e.value.code == 2
