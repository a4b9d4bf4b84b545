"""The `semba ...` commands a Markdown page quotes, and the README's marked convention for
running them (tests/test_readme_commands.py, tests/test_cli_help.py).

Above a fenced block, `<!-- readme-test: {...} -->` (a YAML mapping on one line) says what a
test does with the block's commands:
  run: ci | slow      run them in order in one temporary folder (slow: `make test-slow`)
  skip: REASON        parse them only, and say why they do not run
  sub: {OLD: NEW}     smoke-sized inputs: OLD (a whole word or words of the line) becomes NEW;
                      {cornell50}, {jacquard}, {weights} name ../shared/data's samples
  drop: {PREFIX: WHY} a line that starts with PREFIX is parsed, not run, for that reason
  exit: {PREFIX: [codes]} exit codes other than 0 that a line may end with (a refusal)
A block without a marker is parsed only, and listed as unmarked."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import yaml

MARKER = re.compile(r"<!--\s*readme-test:\s*(\{.*?\})\s*-->\s*\n```")


def commands_of(block: str) -> list[str]:
    """A block's `semba` lines: continuations joined, comments dropped, an optional part in
    [brackets] and the `...` of "one or more" removed."""
    out = []
    for line in block.replace("\\\n", " ").splitlines():
        line = line.split(" #")[0].strip()
        if not line.startswith("semba "):
            continue
        line = re.sub(r"\s\[[^\]]*\]", "", line)
        out.append(re.sub(r"\s+", " ", re.sub(r"\.\.\.(?=\s|$)", "", line)))
    return out


def quoted_commands(text: str) -> list[str]:
    """Every `semba ...` line of a Markdown text's fenced blocks."""
    return [c for b in re.findall(r"```[^\n]*\n(.*?)```", text, re.S) for c in commands_of(b)]


@dataclass
class Block:
    line: int                  # where the block starts in the page
    commands: list[str]
    marker: dict = field(default_factory=dict)

    def runs(self, level: str) -> bool:
        return self.marker.get("run") in ({"ci"} if level == "ci" else {"ci", "slow"})

    def plan(self, paths: dict[str, str]) -> list[tuple[str, str | None, tuple[int, ...]]]:
        """(command as run, why it is not run or None, exit codes it may end with)."""
        out = []
        for c in self.commands:
            why = next((w for p, w in (self.marker.get("drop") or {}).items() if c.startswith(p)), None)
            codes = next((tuple(v) for p, v in (self.marker.get("exit") or {}).items() if c.startswith(p)), (0,))
            for old, new in (self.marker.get("sub") or {}).items():
                c = re.sub(rf"(?<!\S){re.escape(old)}(?!\S)", new.format(**paths).replace("\\", "\\\\"), c)
            out.append((c, why, codes))
        return out


def blocks(text: str) -> list[Block]:
    """The fenced blocks that quote `semba` commands, each with its marker (or none)."""
    found = []
    for m in re.finditer(r"```[^\n]*\n(.*?)```", text, re.S):
        cmds = commands_of(m.group(1))
        if not cmds:
            continue
        before = text[:m.start() + 3]
        mk = None
        for mm in MARKER.finditer(before):
            if mm.end() == m.start() + 3:
                mk = yaml.safe_load(mm.group(1))
        found.append(Block(text[:m.start()].count("\n") + 1, cmds, mk or {}))
    return found
