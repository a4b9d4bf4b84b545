"""The first pass over an untrusted pickle: its opcodes walked, nothing built.

Bounds a stream's length, nesting depth and memo before the unpickler sees it (a deep
tuple overflows the C stack when hashed as a dict key; no Python-level guard catches that).
"""

from __future__ import annotations

import io
import pickle
import pickletools
import struct
from dataclasses import dataclass


@dataclass(frozen=True)
class PickleLimits:
    """What semba's restricted unpickler (semba.models.safe_pickle) accepts from a file.

    Published grasp checkpoints are state dicts of a few hundred tensors or whole-module
    pickles of a few thousand objects, nested some 20 deep; every limit is far above that
    and far below what exhausts a machine. Sizes are tied to the file's own size.
    """

    max_ops: int = 2_000_000  # pickle opcodes in one stream
    max_depth: int = 200  # nesting of containers (deeper ones overflow the C stack when hashed)
    max_memo: int = 1_000_000  # memo entries
    max_tensors: int = 100_000  # tensors in the loaded state dict
    max_tensor_elements: int = 1 << 28  # one tensor (1 GiB of float32)
    # All storages, decompressed, and all tensors made from them may come to at most this
    # many times the file's size (a stored torch zip is 1x), or expand_floor_bytes.
    expand_ratio: float = 4.0
    expand_floor_bytes: int = 64 << 20



class UnsafePickleError(pickle.UnpicklingError):
    """The file asks for something this reader will not do, or is malformed (names the file)."""


_MARK = None
_IN_PLACE = {"APPEND", "APPENDS", "SETITEM", "SETITEMS", "ADDITEMS", "BUILD"}
_PUTS = {"PUT", "BINPUT", "LONG_BINPUT"}
_GETS = {"GET", "BINGET", "LONG_BINGET"}


def scan_pickle(stream: io.BytesIO, limits: PickleLimits | None = None) -> int:
    """Walk one pickle's opcodes without building anything; returns the offset after STOP.

    Tracks, per stack item, how deeply nested it is, so that a deep tuple (which would
    overflow the C stack when hashed as a dict key) is refused before it exists. Raises
    UnsafePickleError (without the file name; the caller adds it).
    """
    limits = limits or PickleLimits()
    stack: list[int | None] = []
    memo: dict[int, int] = {}
    mark_op, slice_op = pickletools.markobject, pickletools.stackslice

    def pop() -> int:
        if not stack or stack[-1] is _MARK:
            raise UnsafePickleError("malformed pickle: stack underflow")
        return stack.pop()

    try:
        for n, (op, arg, pos) in enumerate(pickletools.genops(stream), start=1):
            if n > limits.max_ops:
                raise UnsafePickleError(f"more than {limits.max_ops} pickle opcodes")
            name = op.name
            if name == "STOP":
                return pos + 1
            if name == "MARK":
                stack.append(_MARK)
                continue
            if name in _PUTS or name == "MEMOIZE":
                top = pop()
                stack.append(top)
                memo[len(memo) if name == "MEMOIZE" else arg] = top
                if len(memo) > limits.max_memo:
                    raise UnsafePickleError(f"more than {limits.max_memo} memo entries")
                continue
            if name in _GETS:
                if arg not in memo:
                    raise UnsafePickleError(f"malformed pickle: memo entry {arg} read before it is stored")
                stack.append(memo[arg])
                continue
            if name == "DUP":
                top = pop()
                stack += [top, top]
                continue
            before = op.stack_before
            popped: list[int] = []
            if mark_op in before:
                while stack and stack[-1] is not _MARK:
                    popped.append(stack.pop())
                if not stack:
                    raise UnsafePickleError("malformed pickle: no mark on the stack")
                stack.pop()
                under = before.index(mark_op)
            else:
                under = len([b for b in before if b is not slice_op])
            popped += [pop() for _ in range(under)]
            if name in _IN_PLACE:
                container, items = popped[-1], popped[:-1]
                depth = max([container] + [d + 1 for d in items])
                pushed = [depth]
            else:
                depth = max(popped) + 1 if popped else 0
                pushed = [depth] * len(op.stack_after)
            if depth > limits.max_depth:
                raise UnsafePickleError(f"objects nested deeper than {limits.max_depth}")
            stack += pushed
    except (ValueError, IndexError, EOFError, struct.error) as e:
        raise UnsafePickleError(f"malformed pickle ({e})") from None
    raise UnsafePickleError("truncated pickle (no STOP opcode)")
