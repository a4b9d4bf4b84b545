"""Read torch-pickled checkpoints without executing anything from them.

Published grasp checkpoints are torch.save pickles: state dicts, or whole modules
whose classes live in the publisher's source tree. Unpickling them the usual way
runs whatever callables the file names. This reader allows only a fixed list of
globals; module classes become inert stubs that record their state, and tensors are
rebuilt here from raw bytes (never by calling torch's rebuild functions with
arguments from the file). Anything else is refused with an error naming it.

Both torch layouts are handled: the legacy stream (magic number, protocol, system
info, pickle, storage keys, raw storages) and the zip archive (data.pkl + data/N).
"""

from __future__ import annotations

import collections
import io
import pickle
import struct
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

LEGACY_MAGIC = 0x1950A86A20F9469CFC6C

STORAGE_DTYPES = {
    "FloatStorage": torch.float32, "DoubleStorage": torch.float64, "HalfStorage": torch.float16,
    "BFloat16Storage": torch.bfloat16, "LongStorage": torch.int64, "IntStorage": torch.int32,
    "ShortStorage": torch.int16, "CharStorage": torch.int8, "ByteStorage": torch.uint8, "BoolStorage": torch.bool,
}


class UnsafePickleError(pickle.UnpicklingError):
    """The file asks for something this reader will not do (names the global)."""


@dataclass
class _StorageType:
    dtype: torch.dtype


@dataclass
class _StorageRef:
    key: str
    dtype: torch.dtype
    numel: int
    data: torch.Tensor | None = None  # flat, filled after the pickle is read


@dataclass
class _TensorRef:
    storage: _StorageRef
    offset: int
    size: tuple
    stride: tuple

    def materialise(self) -> torch.Tensor:
        if self.storage.data is None:
            raise UnsafePickleError(f"tensor refers to storage {self.storage.key!r}, which the file does not contain")
        flat = self.storage.data
        need = self.offset + sum((s - 1) * st for s, st in zip(self.size, self.stride)) + 1 if self.size else self.offset + 1
        if any(s == 0 for s in self.size):
            return torch.empty(self.size, dtype=flat.dtype)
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


def _rebuild_tensor(storage, storage_offset, size, stride, *rest):
    if not isinstance(storage, _StorageRef):
        raise UnsafePickleError("tensor rebuilt from something that is not a storage")
    return _TensorRef(storage, int(storage_offset), tuple(int(s) for s in size), tuple(int(s) for s in stride))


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


class _Restricted(pickle.Unpickler):
    def __init__(self, f, storages: dict[str, _StorageRef], seen: list[str]):
        super().__init__(f)
        self._storages = storages
        self._seen = seen
        self._stubs: dict[str, type] = {}

    def find_class(self, module: str, name: str):
        qual = f"{module}.{name}"
        if qual not in self._seen:
            self._seen.append(qual)
        if (module, name) in SAFE_FUNCTIONS:
            return SAFE_FUNCTIONS[(module, name)]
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
        if not (isinstance(pid, tuple) and pid and pid[0] == "storage"):
            raise UnsafePickleError(f"unsupported persistent id {pid!r}")
        _, stype, key, _location, numel = pid[:5]
        if not isinstance(stype, _StorageType):
            raise UnsafePickleError(f"storage of unknown type {stype!r}")
        key = str(key)
        if key not in self._storages:
            self._storages[key] = _StorageRef(key, stype.dtype, int(numel))
        return self._storages[key]


def _plain_load(f):
    """A pickle that may hold only plain data (the legacy header records)."""

    class Plain(pickle.Unpickler):
        def find_class(self, module, name):
            raise UnsafePickleError(f"refused global {module}.{name} in a checkpoint header")

    return Plain(f).load()


def _element_size(dtype: torch.dtype) -> int:
    return torch.empty((), dtype=dtype).element_size()


def _resolve(obj):
    """Replace tensor references by real tensors, recursively (stubs keep their state)."""
    if isinstance(obj, _TensorRef):
        return obj.materialise()
    if isinstance(obj, collections.OrderedDict):
        return collections.OrderedDict((k, _resolve(v)) for k, v in obj.items())
    if isinstance(obj, dict):
        return {k: _resolve(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_resolve(v) for v in obj)
    if isinstance(obj, ModuleStub):
        obj.state = _resolve(obj.state)
        return obj
    return obj


def safe_load(path: str | Path) -> Unpickled:
    """Load a torch checkpoint file without executing code from it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: checkpoint not found")
    seen: list[str] = []
    storages: dict[str, _StorageRef] = {}
    if zipfile.is_zipfile(path):
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            pkl = next((n for n in names if n.endswith("/data.pkl") or n == "data.pkl"), None)
            if pkl is None:
                raise UnsafePickleError(f"{path}: zip checkpoint without data.pkl")
            prefix = pkl[: -len("data.pkl")]
            obj = _Restricted(io.BytesIO(z.read(pkl)), storages, seen).load()
            for key, ref in storages.items():
                raw = z.read(f"{prefix}data/{key}")
                ref.data = _bytes_to_tensor(raw, ref, path)
    else:
        with open(path, "rb") as f:
            try:
                magic = _plain_load(f)
            except (pickle.UnpicklingError, EOFError, ValueError) as e:
                raise UnsafePickleError(f"{path}: not a torch checkpoint ({e})") from None
            if magic != LEGACY_MAGIC:
                raise UnsafePickleError(f"{path}: not a torch checkpoint (bad magic number)")
            _plain_load(f)  # protocol version
            _plain_load(f)  # system info
            obj = _Restricted(f, storages, seen).load()
            keys = _plain_load(f)
            for key in keys:
                ref = storages.get(str(key))
                if ref is None:
                    raise UnsafePickleError(f"{path}: storage {key!r} listed but never used")
                (n,) = struct.unpack("<q", f.read(8))
                size = n * _element_size(ref.dtype)
                raw = f.read(size)
                if len(raw) != size:
                    raise UnsafePickleError(f"{path}: truncated storage {key!r}")
                ref.data = _bytes_to_tensor(raw, ref, path)
    return Unpickled(_resolve(obj), seen)


def _bytes_to_tensor(raw: bytes, ref: _StorageRef, path: Path) -> torch.Tensor:
    es = _element_size(ref.dtype)
    if len(raw) % es:
        raise UnsafePickleError(f"{path}: storage {ref.key!r} has a partial element")
    if not raw:
        return torch.empty(0, dtype=ref.dtype)
    return torch.frombuffer(bytearray(raw), dtype=ref.dtype).clone()


def flatten_module(stub: ModuleStub, prefix: str = "") -> collections.OrderedDict:
    """The state dict a pickled module would have: parameters and buffers by dotted name."""
    out: collections.OrderedDict = collections.OrderedDict()
    st = stub.state if isinstance(stub.state, dict) else {}
    for group in ("_parameters", "_buffers"):
        for name, t in (st.get(group) or {}).items():
            if isinstance(t, torch.Tensor):
                out[prefix + name] = t
    for name, child in (st.get("_modules") or {}).items():
        if isinstance(child, ModuleStub):
            out.update(flatten_module(child, f"{prefix}{name}."))
    return out


def load_state_dict(path: str | Path) -> tuple[collections.OrderedDict, dict]:
    """(state dict, info) from a state-dict file or a whole-module pickle, safely."""
    u = safe_load(path)
    obj = u.obj
    info = {"globals": u.globals_seen}
    if isinstance(obj, ModuleStub):
        info["class"] = obj.qualname
        info["attributes"] = {k: v for k, v in (obj.state or {}).items()
                              if not k.startswith("_") and isinstance(v, (bool, int, float, str))}
        return flatten_module(obj), info
    if isinstance(obj, dict):
        for key in ("state_dict", "model_state_dict", "model"):
            if key in obj and isinstance(obj[key], (dict, ModuleStub)):
                inner = obj[key]
                return (flatten_module(inner) if isinstance(inner, ModuleStub) else collections.OrderedDict(inner)), info
        tensors = collections.OrderedDict((k, v) for k, v in obj.items() if isinstance(v, torch.Tensor))
        if tensors:
            return tensors, info
    raise UnsafePickleError(f"{path}: holds neither a state dict nor a module")
