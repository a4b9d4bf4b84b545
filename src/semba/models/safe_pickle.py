"""Read torch-pickled checkpoints without executing anything from them.

Published grasp checkpoints are torch.save pickles: state dicts, or whole modules
whose classes live in the publisher's source tree. Unpickling them the usual way
runs whatever callables the file names. This reader allows only a fixed list of
globals; module classes become inert stubs that record their state, and tensors are
rebuilt here from raw bytes (never by calling torch's rebuild functions with
arguments from the file). Anything else is refused with an error naming it.

A hostile file may also attack the reader itself, so before anything is unpickled the
opcode stream is walked once (`scan_pickle`) to bound its length, its nesting depth
and its memo; every size (storages, tensors, the archive's members) is tied to what the
file can hold (`semba.models.pickle_scan.PickleLimits`); and every failure of the untrusted parse,
whatever Python raised, becomes an `UnsafePickleError` naming the file.

Both torch layouts are handled: the legacy stream (magic number, protocol, system
info, pickle, storage keys, raw storages) and the zip archive (data.pkl + data/N).
A `.safetensors` file, the safe format, is read by the safetensors library.
"""

from __future__ import annotations

import _compat_pickle
import collections
import functools
import io
import math
import pickle
import struct
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from .pickle_scan import PickleLimits, UnsafePickleError, scan_pickle

LEGACY_MAGIC = 0x1950A86A20F9469CFC6C
LIMITS = PickleLimits()

STORAGE_DTYPES = {
    "FloatStorage": torch.float32, "DoubleStorage": torch.float64, "HalfStorage": torch.float16,
    "BFloat16Storage": torch.bfloat16, "LongStorage": torch.int64, "IntStorage": torch.int32,
    "ShortStorage": torch.int16, "CharStorage": torch.int8, "ByteStorage": torch.uint8, "BoolStorage": torch.bool,
}


@dataclass
class _StorageType:
    dtype: torch.dtype


@dataclass
class _StorageRef:
    key: str
    dtype: torch.dtype
    numel: int
    data: torch.Tensor | None = None  # flat, filled after the pickle is read


@dataclass(eq=False)
class _TensorRef:
    storage: _StorageRef
    offset: int
    size: tuple
    stride: tuple

    @property
    def numel(self) -> int:
        return math.prod(self.size)

    def materialise(self) -> torch.Tensor:
        if self.storage.data is None:
            raise UnsafePickleError(f"tensor refers to storage {self.storage.key!r}, which the file does not contain")
        flat = self.storage.data
        if self.numel == 0:
            return torch.empty(self.size, dtype=flat.dtype)
        need = self.offset + sum((s - 1) * st for s, st in zip(self.size, self.stride)) + 1
        if need > flat.numel():
            raise UnsafePickleError(f"tensor of size {self.size} overruns its storage {self.storage.key!r}")
        return flat.as_strided(self.size, self.stride, self.offset).clone()


class ModuleStub:
    """Stands in for a pickled nn.Module (or other allowed class): it only records state."""

    qualname = "?"

    def __init__(self, *args, **kwargs):
        self.state: Any = None

    def __setstate__(self, state):
        self.state = state


def _int(v, what: str) -> int:
    # bool is an int to Python, not to a tensor's geometry
    if isinstance(v, bool) or not isinstance(v, int):
        raise UnsafePickleError(f"tensor {what} is {v!r}, not an integer")
    if v < 0:
        raise UnsafePickleError(f"tensor {what} is negative ({v})")
    return v


def _rebuild_tensor(storage, storage_offset, size, stride, *rest, limits: PickleLimits = LIMITS):
    if not isinstance(storage, _StorageRef):
        raise UnsafePickleError("tensor rebuilt from something that is not a storage")
    if not isinstance(size, tuple) or not isinstance(stride, tuple) or len(size) != len(stride):
        raise UnsafePickleError(f"tensor size {size!r} and stride {stride!r} do not describe a tensor")
    ref = _TensorRef(storage, _int(storage_offset, "offset"), tuple(_int(s, "size") for s in size),
                     tuple(_int(s, "stride") for s in stride))
    # A checkpoint's tensors are views of their storage, never larger than it: a stride-0
    # "expanded" tensor of 2^34 elements over one stored float would be cloned to 64 GiB.
    if ref.numel > max(storage.numel, 1) or ref.numel > limits.max_tensor_elements:
        raise UnsafePickleError(f"tensor of size {ref.size} ({ref.numel} elements) is larger than its storage "
                                f"{storage.key!r} ({storage.numel} elements) or the limit "
                                f"({limits.max_tensor_elements})")
    return ref


def _rebuild_parameter(data, *rest):
    return data


SAFE_FUNCTIONS = {
    ("torch._utils", "_rebuild_tensor_v2"): _rebuild_tensor,
    ("torch._utils", "_rebuild_tensor"): _rebuild_tensor,
    ("torch._utils", "_rebuild_parameter"): _rebuild_parameter,
    ("collections", "OrderedDict"): collections.OrderedDict,
    ("builtins", "set"): set,
    ("builtins", "frozenset"): frozenset,
    ("torch", "Size"): tuple,
}

# Classes that become stubs: torch layers and the published grasp models' own classes.
STUB_PREFIXES = ("torch.nn.modules.", "inference.models.", "models.", "ggcnn", "grconvnet", "fcgnet", "senet")


@dataclass
class Unpickled:
    obj: Any
    globals_seen: list[str] = field(default_factory=list)


# -- the restricted unpickler ---------------------------------------------------------------

class _Restricted(pickle._Unpickler):
    """The pure-Python unpickler, so that BUILD can be checked (the C one cannot be hooked):
    state may be set on stubs and on plain OrderedDicts (a state dict's _metadata) only."""

    dispatch = dict(pickle._Unpickler.dispatch)

    def __init__(self, f, storages: dict[str, _StorageRef], seen: dict[str, None], limits: PickleLimits):
        super().__init__(f)
        self._limits = limits
        self._storages = storages
        self._seen = seen  # a dict as an ordered set: 40,000 globals must not cost 40,000^2
        self._stubs: dict[str, type] = {}

    def load_build(self):
        state = self.stack.pop()
        inst = self.stack[-1]
        if isinstance(inst, ModuleStub):
            inst.__setstate__(state)
        elif type(inst) is collections.OrderedDict and isinstance(state, dict) \
                and all(isinstance(k, str) for k in state):
            inst.__dict__.update(state)
        else:
            raise UnsafePickleError(f"refused to set state on a {type(inst).__name__} (only on module stubs "
                                    "and state dicts)")

    dispatch[pickle.BUILD[0]] = load_build

    def find_class(self, module: str, name: str):
        if self.proto < 3:  # protocol 2 (torch's) spells Python 3 names the Python 2 way
            module, name = _compat_pickle.NAME_MAPPING.get((module, name), (module, name))
            module = _compat_pickle.IMPORT_MAPPING.get(module, module)
        qual = f"{module}.{name}"
        self._seen.setdefault(qual, None)
        if (module, name) in SAFE_FUNCTIONS:
            fn = SAFE_FUNCTIONS[(module, name)]
            return functools.partial(fn, limits=self._limits) if fn is _rebuild_tensor else fn
        if module == "torch" and name in STORAGE_DTYPES:
            return _StorageType(STORAGE_DTYPES[name])
        if module.startswith(STUB_PREFIXES) and name[:1].isupper():
            if qual not in self._stubs:
                self._stubs[qual] = type(name, (ModuleStub,), {"qualname": qual})
            return self._stubs[qual]
        raise UnsafePickleError(f"refused global {qual!r}: not a tensor, container or known layer class")

    def persistent_load(self, pid):
        if isinstance(pid, tuple) and len(pid) >= 2 and pid[0] == "module":
            # Legacy whole-module pickles record each class's source file; only the class is used,
            # and it is already a stub (find_class made it).
            if isinstance(pid[1], type) and issubclass(pid[1], ModuleStub):
                return pid[1]
            raise UnsafePickleError(f"module record for a class that is not allowed: {pid[1]!r}")
        if not (isinstance(pid, tuple) and len(pid) >= 5 and pid[0] == "storage"):
            raise UnsafePickleError(f"unsupported persistent id {str(pid)[:80]}")
        _, stype, key, _location, numel = pid[:5]
        if not isinstance(stype, _StorageType):
            raise UnsafePickleError(f"storage of unknown type {str(stype)[:80]}")
        if not isinstance(key, (str, int)) or isinstance(key, bool):
            raise UnsafePickleError(f"storage key {str(key)[:80]} is not a name")
        numel = _int(numel, "storage size")
        key = str(key)
        if key not in self._storages:
            self._storages[key] = _StorageRef(key, stype.dtype, numel)
        elif self._storages[key].numel != numel or self._storages[key].dtype != stype.dtype:
            raise UnsafePickleError(f"storage {key!r} declared twice with different sizes or types")
        return self._storages[key]


def _plain_load(f, limits: PickleLimits):
    """A pickle that may hold only plain data (the legacy header records)."""

    class Plain(pickle.Unpickler):
        def find_class(self, module, name):
            raise UnsafePickleError(f"refused global {module}.{name} in a checkpoint header")

    start = f.tell()
    scan_pickle(f, limits)
    f.seek(start)
    return Plain(f).load()


def _element_size(dtype: torch.dtype) -> int:
    return torch.empty((), dtype=dtype).element_size()


class _Budget:
    """Bytes the reader may still create from the file (storages, then tensors)."""

    def __init__(self, file_bytes: int, limits: PickleLimits):
        self.left = max(limits.expand_ratio * file_bytes, limits.expand_floor_bytes)
        self.total = self.left

    def take(self, n: int, what: str) -> None:
        self.left -= n
        if self.left < 0:
            raise UnsafePickleError(f"{what} would take the file past {self.total / 2 ** 20:.0f} MiB of memory "
                                    "(more than the file can hold)")


def _resolve(obj, memo: dict, budget: _Budget):
    """Replace tensor references by real tensors (stubs keep their state). Shared objects are
    resolved once and stay shared, so a small file of mutually referring memo entries is
    walked in linear time; cycles stay cycles."""
    key = id(obj)
    if key in memo:
        return memo[key]
    if isinstance(obj, _TensorRef):
        budget.take(obj.numel * _element_size(obj.storage.dtype), f"tensor of size {obj.size}")
        out = memo[key] = obj.materialise()
        return out
    if isinstance(obj, dict):
        out = memo[key] = type(obj)() if type(obj) in (dict, collections.OrderedDict) else {}
        for k, v in obj.items():
            out[k] = _resolve(v, memo, budget)
        return out
    if isinstance(obj, list):
        out = memo[key] = []
        out.extend(_resolve(v, memo, budget) for v in obj)
        return out
    if isinstance(obj, tuple):
        out = memo[key] = tuple(_resolve(v, memo, budget) for v in obj)
        return out
    if isinstance(obj, ModuleStub):
        memo[key] = obj
        obj.state = _resolve(obj.state, memo, budget)
        return obj
    return obj


def _read_member(z: zipfile.ZipFile, name: str, budget: _Budget, what: str) -> bytes:
    try:
        info = z.getinfo(name)
    except KeyError:
        raise UnsafePickleError(f"{what} ({name}) is missing from the archive") from None
    budget.take(info.file_size, what)  # the header's size, checked before decompressing
    with z.open(info) as fh:
        raw = fh.read(info.file_size + 1)
    if len(raw) != info.file_size:
        raise UnsafePickleError(f"{what} ({name}) is not the size its header says")
    return raw


def _load_zip(path: Path, storages, seen, budget: _Budget, limits: PickleLimits):
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        pkl = next((n for n in sorted(names) if n.endswith("/data.pkl") or n == "data.pkl"), None)
        if pkl is None:
            raise UnsafePickleError("zip checkpoint without data.pkl")
        prefix = pkl[: -len("data.pkl")]
        data = io.BytesIO(_read_member(z, pkl, budget, "data.pkl"))
        scan_pickle(data, limits)
        data.seek(0)
        obj = _Restricted(data, storages, seen, limits).load()
        for key, ref in storages.items():
            need = ref.numel * _element_size(ref.dtype)
            name = f"{prefix}data/{key}"
            if name in names and z.getinfo(name).file_size < need:
                raise UnsafePickleError(f"storage {key!r} holds {z.getinfo(name).file_size} bytes, "
                                        f"its record says {need}")
            raw = _read_member(z, name, budget, f"storage {key!r}")
            ref.data = _bytes_to_tensor(raw[:need], ref)
    return obj


def _load_legacy(f: io.BytesIO, storages, seen, budget: _Budget, limits: PickleLimits):
    try:
        magic = _plain_load(f, limits)
    except UnsafePickleError as e:
        raise UnsafePickleError(f"not a torch checkpoint ({e})") from None
    if magic != LEGACY_MAGIC:
        raise UnsafePickleError("not a torch checkpoint (bad magic number)")
    _plain_load(f, limits)  # protocol version
    _plain_load(f, limits)  # system info
    start = f.tell()
    scan_pickle(f, limits)
    f.seek(start)
    obj = _Restricted(f, storages, seen, limits).load()
    keys = _plain_load(f, limits)
    if not isinstance(keys, (list, tuple)):
        raise UnsafePickleError("storage key list is not a list")
    for key in keys:
        ref = storages.get(str(key))
        if ref is None:
            raise UnsafePickleError(f"storage {key!r} listed but never used")
        head = f.read(8)
        if len(head) != 8:
            raise UnsafePickleError(f"truncated storage {key!r}")
        (n,) = struct.unpack("<q", head)
        size = n * _element_size(ref.dtype)
        left = len(f.getbuffer()) - f.tell()
        if n < 0 or size > left:
            raise UnsafePickleError(f"storage {key!r} claims {size} bytes, the file has {left} left")
        budget.take(size, f"storage {key!r}")
        ref.data = _bytes_to_tensor(f.read(size), ref)
    return obj


def _is_safetensors(path: Path) -> bool:
    if path.suffix == ".safetensors":
        return True
    with open(path, "rb") as f:
        head = f.read(9)
    # safetensors: an 8-byte little-endian header length, then a JSON object
    return len(head) == 9 and head[8:9] == b"{" and struct.unpack("<Q", head[:8])[0] < path.stat().st_size


def safe_load(path: str | Path, limits: PickleLimits | None = None) -> Unpickled:
    """Load a torch checkpoint file without executing code from it."""
    path = Path(path)
    limits = limits or LIMITS
    if not path.is_file():
        raise FileNotFoundError(f"{path}: checkpoint not found")
    seen: dict[str, None] = {}
    storages: dict[str, _StorageRef] = {}
    try:
        budget = _Budget(path.stat().st_size, limits)
        if zipfile.is_zipfile(path):
            obj = _load_zip(path, storages, seen, budget, limits)
        else:
            obj = _load_legacy(io.BytesIO(path.read_bytes()), storages, seen, budget, limits)
        obj = _resolve(obj, {}, budget)
    except UnsafePickleError as e:
        raise UnsafePickleError(f"{path}: {e}") from None
    except (pickle.UnpicklingError, EOFError, RecursionError, TypeError, ValueError, AttributeError, KeyError,
            IndexError, OverflowError, struct.error, zipfile.BadZipFile, NotImplementedError,
            UnicodeDecodeError) as e:
        # Whatever the malformed stream made Python raise: the file is bad, not semba.
        raise UnsafePickleError(f"{path}: malformed checkpoint ({type(e).__name__}: {str(e)[:200]})") from None
    return Unpickled(obj, list(seen))


def _bytes_to_tensor(raw: bytes, ref: _StorageRef) -> torch.Tensor:
    es = _element_size(ref.dtype)
    if len(raw) % es:
        raise UnsafePickleError(f"storage {ref.key!r} has a partial element")
    if len(raw) // es < ref.numel:
        raise UnsafePickleError(f"storage {ref.key!r} holds {len(raw) // es} elements, its record says {ref.numel}")
    if not raw:
        return torch.empty(0, dtype=ref.dtype)
    return torch.frombuffer(bytearray(raw), dtype=ref.dtype).clone()


def flatten_module(stub: ModuleStub, prefix: str = "", limits: PickleLimits = LIMITS, _path: frozenset = frozenset(),
                   _out: collections.OrderedDict | None = None) -> collections.OrderedDict:
    """The state dict a pickled module would have: parameters and buffers by dotted name."""
    out = collections.OrderedDict() if _out is None else _out
    if id(stub) in _path:
        raise UnsafePickleError(f"module {prefix.rstrip('.') or '(root)'} contains itself")
    path = _path | {id(stub)}
    st = stub.state if isinstance(stub.state, dict) else {}
    for group in ("_parameters", "_buffers"):
        params = st.get(group) or {}
        if not isinstance(params, dict):
            raise UnsafePickleError(f"module {prefix.rstrip('.') or '(root)'}: {group} is not a dict")
        for name, t in params.items():
            if isinstance(t, torch.Tensor):
                out[f"{prefix}{name}"] = t
                if len(out) > limits.max_tensors:
                    raise UnsafePickleError(f"more than {limits.max_tensors} tensors")
    children = st.get("_modules") or {}
    if not isinstance(children, dict):
        raise UnsafePickleError(f"module {prefix.rstrip('.') or '(root)'}: _modules is not a dict")
    for name, child in children.items():
        if isinstance(child, ModuleStub):
            flatten_module(child, f"{prefix}{name}.", limits, path, out)
    return out


def _check_state(state: dict) -> collections.OrderedDict:
    out = collections.OrderedDict()
    for k, v in state.items():
        if not isinstance(k, str):
            raise UnsafePickleError(f"state dict key {str(k)[:80]} is not a name")
        if not isinstance(v, torch.Tensor):
            raise UnsafePickleError(f"state dict entry {k!r} is a {type(v).__name__}, not a tensor")
        out[k] = v
    if len(out) > LIMITS.max_tensors:
        raise UnsafePickleError(f"more than {LIMITS.max_tensors} tensors (PickleLimits.max_tensors)")
    return out


def _state_of(obj, info: dict) -> collections.OrderedDict:
    """The state dict an unpickled object holds (a module, a state dict, or one under a key)."""
    if isinstance(obj, ModuleStub):
        info["class"] = obj.qualname
        info["attributes"] = {k: v for k, v in (obj.state if isinstance(obj.state, dict) else {}).items()
                              if isinstance(k, str) and not k.startswith("_") and isinstance(v, (bool, int, float, str))}
        return flatten_module(obj)
    if isinstance(obj, dict):
        for key in ("state_dict", "model_state_dict", "model"):
            inner = obj.get(key)
            if isinstance(inner, ModuleStub):
                return flatten_module(inner)
            if isinstance(inner, dict):
                return _check_state(inner)
        tensors = {k: v for k, v in obj.items() if isinstance(v, torch.Tensor)}
        if tensors:
            return _check_state(tensors)
    raise UnsafePickleError("holds neither a state dict nor a module")


def load_state_dict(path: str | Path) -> tuple[collections.OrderedDict, dict]:
    """(state dict, info) from a safetensors file, a state-dict file or a whole-module pickle, safely."""
    path = Path(path)
    if path.is_file() and _is_safetensors(path):
        from safetensors.torch import load_file

        try:
            return collections.OrderedDict(load_file(str(path))), {"globals": [], "format": "safetensors"}
        except Exception as e:  # the library's own error types
            raise UnsafePickleError(f"{path}: cannot read safetensors ({str(e)[:200]})") from None
    u = safe_load(path)
    info = {"globals": u.globals_seen}
    try:
        return _state_of(u.obj, info), info
    except UnsafePickleError as e:
        raise UnsafePickleError(f"{path}: {e}") from None
