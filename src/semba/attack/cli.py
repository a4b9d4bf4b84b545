"""CLI commands of the attack: mssa, poison, attack, demo."""

from __future__ import annotations


def add_attack_commands(sub) -> None:
    return None
