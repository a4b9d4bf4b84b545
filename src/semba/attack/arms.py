"""The two arms trained side by side (AttackConfig.arms: side-by-side).

The clean arm trains in a spawned process while this one goes on to the label, the poisoned
data and the poisoned arm; both get half of this process's torch threads, also when the clean
arm is already trained, so that a run's models do not depend on what was done before.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable


def arm_threads() -> int:
    """Each arm's torch threads side by side: half of this process's, at least one."""
    import torch

    return max(1, torch.get_num_threads() // 2)


class CleanArm:
    """The clean arm's training in a process of its own; `wait()` before its model is read.
    target(*args, threads): a module-level function that trains it (the pipeline's)."""

    def __init__(self, target: Callable, args: tuple, threads: int):
        # spawn: a forked child would inherit torch's thread pools (and can deadlock in them)
        self.proc = mp.get_context("spawn").Process(target=target, args=(*args, threads), name="semba-clean-arm")
        self.proc.start()

    def stop(self) -> None:
        """Ends the clean arm's process (this one was interrupted; the arm resumes from its epochs)."""
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join()

    def wait(self) -> bool:
        """True where the clean arm finished; False where its process failed (the caller trains
        it here, resuming from its epochs, so the error shows where the user reads)."""
        self.proc.join()
        return self.proc.exitcode == 0


__all__ = ["CleanArm", "arm_threads"]
