"""Hostile checkpoint files: each case is built here, as an attacker would make it, and must
end in an error that names the file, within bounded memory, with nothing executed."""

from __future__ import annotations

import collections
import io
import pickle
import struct
import zipfile

import pytest
import torch
import torch._utils

from semba.models.checkpoint import CheckpointError, import_checkpoint, load_checkpoint
from semba.models.pickle_scan import PickleLimits
from semba.models.registry import build_model
from semba.models.safe_pickle import UnsafePickleError, load_state_dict, safe_load


# -- building pickles ----------------------------------------------------------------------
class Storage:
    """Stands for a storage in the pickle: written as torch's persistent id."""

    def __init__(self, key, numel, stype=torch.FloatStorage, pid=None):
        self.pid = pid if pid is not None else ("storage", stype, str(key), "cpu", numel)


class Call:
    """Pickles as a call of `fn` on `args` (then BUILD with `state` when given)."""

    def __init__(self, fn, *args, state=None):
        self.fn, self.args, self.state = fn, args, state

    def __reduce__(self):
        return (self.fn, self.args) if self.state is None else (self.fn, self.args, self.state)

    def __call__(self, *args):  # pickle wants the callable of a call to look callable
        raise AssertionError("never called: only pickled")


class _Pickler(pickle.Pickler):
    def persistent_id(self, obj):
        return obj.pid if isinstance(obj, Storage) else None


def dumps(obj) -> bytes:
    buf = io.BytesIO()
    _Pickler(buf, protocol=2).dump(obj)
    return buf.getvalue()


def tensor(storage: Storage, size, stride, offset=0):
    return Call(torch._utils._rebuild_tensor_v2, storage, offset, tuple(size), tuple(stride), False,
                collections.OrderedDict())


def zip_checkpoint(path, pkl: bytes, storages: dict[str, bytes], compress=zipfile.ZIP_STORED):
    with zipfile.ZipFile(path, "w", compress) as z:
        z.writestr("archive/data.pkl", pkl)
        for k, raw in storages.items():
            z.writestr(f"archive/data/{k}", raw)
    return path


def floats(n: int) -> bytes:
    return struct.pack(f"<{n}f", *range(n))


def refused(path, *words):
    with pytest.raises(UnsafePickleError) as e:
        load_state_dict(path)
    msg = str(e.value)
    assert str(path) in msg, msg
    for w in words:
        assert w in msg, msg
    return msg


# -- item 1: the C stack ---------------------------------------------------------------------
def segfault_pickle(path, depth=1_000_000):
    # {(((...1...),),): 1}: hashing the key recurses once per level in C
    path.write_bytes(b"\x80\x02}" + b")" + b"\x85" * depth + b"K\x01s.")
    return path


def test_deeply_nested_key_is_refused_before_unpickling(tmp_path):
    refused(segfault_pickle(tmp_path / "seg.pt"), "nested deeper than")
    # the same inside a zip archive
    refused(zip_checkpoint(tmp_path / "seg.zip", (tmp_path / "seg.pt").read_bytes(), {}), "nested deeper")


# -- item 2: memory and time --------------------------------------------------------------
def test_expanded_tensors_larger_than_their_storage_are_refused(tmp_path):
    f = tmp_path / "expand.pt"
    torch.save({"x": torch.zeros(1).expand(2 ** 28)}, f)
    refused(f, "larger than its storage")
    f = tmp_path / "conv.pt"
    torch.save({"conv1.weight": torch.zeros(1).expand(200000, 4, 9, 9)}, f)
    refused(f, "larger than its storage")


def test_channel_width_from_a_file_is_bounded(tmp_path):
    model = build_model("grconvnet", "rgbd", channel_size=4)
    from semba.models.checkpoint import save_checkpoint

    ck = save_checkpoint(model, tmp_path / "ck")
    cfg = (ck / "config.json").read_text().replace('"channel_size": 4', '"channel_size": 100000')
    (ck / "config.json").write_text(cfg)
    with pytest.raises(CheckpointError, match="channel_size must be an integer from 1 to"):
        load_checkpoint(ck)
    # A published file whose first convolution claims 100,000 channels (a real, small tensor).
    f = tmp_path / "wide.pt"
    torch.save({"conv1.weight": torch.zeros(1).expand(100000, 1, 1, 1).clone()[:, :, :, :]}, f)
    with pytest.raises(CheckpointError, match="wide.pt: channel_size must be an integer from 1 to"):
        import_checkpoint(f, "grconvnet", "rgbd", tmp_path / "out")


def dag_pickle(levels: int, leaf) -> bytes:
    node = [leaf]
    for _ in range(levels):
        node = [node, node]  # shared: the file stays small, a tree walk does not
    return dumps({"x": node})


def test_shared_references_are_resolved_once(tmp_path):
    s = Storage(0, 4)
    f = zip_checkpoint(tmp_path / "dag.pt", dag_pickle(60, tensor(s, (4,), (1,))), {"0": floats(4)})
    u = safe_load(f)
    node = u.obj["x"]
    assert node[0] is node[1]  # still shared, not copied 2^60 times
    while len(node) == 2:
        node = node[0]
    assert torch.equal(node[0], torch.arange(4, dtype=torch.float32))


def test_cycles_are_kept_or_refused_not_recursed(tmp_path):
    cyc = []
    cyc.append(cyc)
    f = tmp_path / "cyc.pt"
    zip_checkpoint(f, dumps({"x": cyc}), {})
    u = safe_load(f)
    assert u.obj["x"][0] is u.obj["x"]
    refused(f, "neither a state dict nor a module")

    class Loop:
        def __reduce__(self):
            return (torch.nn.modules.conv.Conv2d, (), {"_modules": {"me": self}, "_parameters": {}})

    zip_checkpoint(tmp_path / "loop.pt", dumps(Loop()), {})
    refused(tmp_path / "loop.pt", "contains itself")


def test_zip_bomb_is_refused_from_its_header(tmp_path):
    f = tmp_path / "bomb.pt"
    n = 200 << 18  # 200 MiB of zero floats: deflates to a few hundred KB
    pkl = dumps({"w": tensor(Storage(0, n), (n,), (1,))})
    with zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("archive/data.pkl", pkl)
        with z.open("archive/data/0", "w") as out:
            chunk = bytes(1 << 22)
            for _ in range(n * 4 // len(chunk)):
                out.write(chunk)
    assert f.stat().st_size < 2 << 20
    refused(f, "more than the file can hold")
    # The limit is a stated setting: a caller may allow more.
    u = safe_load(f, PickleLimits(expand_floor_bytes=1 << 30))
    assert u.obj["w"].numel() == n


def test_many_globals_are_read_in_linear_time(tmp_path):
    f = tmp_path / "globals.pt"
    body = b"".join(b"ctorch.nn.modules.x\nL%d\n" % i for i in range(40_000))
    f.write_bytes(b"\x80\x02(" + body + b"l.")
    zip_checkpoint(tmp_path / "g.zip", f.read_bytes(), {})
    u = safe_load(tmp_path / "g.zip")
    assert len(u.globals_seen) == 40_000


# -- item 3: malformed files end in errors, not tracebacks -------------------------------------
def test_truncated_files(tmp_path):
    sd = {"a": torch.arange(6.0).reshape(2, 3)}
    for new in (True, False):
        f = tmp_path / f"full_{new}.pt"
        torch.save(sd, f, _use_new_zipfile_serialization=new)
        assert torch.equal(load_state_dict(f)[0]["a"], sd["a"])
        raw = f.read_bytes()
        for cut in (len(raw) // 2, len(raw) - 3, 40):
            g = tmp_path / f"cut_{new}_{cut}.pt"
            g.write_bytes(raw[:cut])
            refused(g)


@pytest.mark.parametrize("case", ["memo", "short_pid", "count", "set", "call_stub", "negative_stride",
                                  "negative_offset", "negative_size", "missing_storage", "not_tensor",
                                  "bool_size", "storage_twice"])
def test_malformed_structures(tmp_path, case):
    f = tmp_path / f"{case}.pt"
    s = Storage(0, 4)
    data = {"0": floats(4)}
    if case == "memo":
        pkl = b"\x80\x02h\x05."  # BINGET 5 with an empty memo
        words = ("memo entry 5",)
    elif case == "short_pid":
        pkl = dumps({"a": tensor(Storage(0, 4, pid=("storage",)), (4,), (1,))})
        words = ("persistent id",)
    elif case == "count":
        pkl = dumps({"a": tensor(Storage(0, 4, pid=("storage", torch.FloatStorage, "0", "cpu", "four")), (4,), (1,))})
        words = ("storage size",)
    elif case == "set":
        pkl = dumps({"a": Call(set, [[1], [2]])})
        words = ("TypeError",)
    elif case == "call_stub":
        pkl = dumps({"a": Call(Call(torch.nn.modules.conv.Conv2d), 1)})
        words = ("malformed",)
    elif case == "negative_stride":
        pkl = dumps({"a": tensor(s, (2,), (-1,))})
        words = ("negative",)
    elif case == "negative_offset":
        pkl = dumps({"a": tensor(s, (2,), (1,), offset=-3)})
        words = ("negative",)
    elif case == "negative_size":
        pkl = dumps({"a": tensor(s, (-2,), (1,))})
        words = ("negative",)
    elif case == "bool_size":
        pkl = dumps({"a": tensor(s, (True,), (1,))})
        words = ("not an integer",)
    elif case == "missing_storage":
        pkl, data = dumps({"a": tensor(s, (4,), (1,))}), {}
        words = ("missing from the archive",)
    elif case == "storage_twice":
        pkl = dumps({"a": tensor(s, (4,), (1,)), "b": tensor(Storage(0, 9), (4,), (1,))})
        words = ("declared twice",)
    else:  # a state dict entry that is not a tensor
        pkl = dumps({"state_dict": {"conv1.weight": tensor(s, (4,), (1,)), "conv1.bias": "hello"}})
        words = ("'conv1.bias' is a str",)
    zip_checkpoint(f, pkl, data)
    refused(f, *words)


# -- item 4: BUILD, names, safetensors ----------------------------------------------------------
def test_build_cannot_change_the_readers_own_functions(tmp_path):
    from semba.models import safe_pickle

    before = safe_pickle._rebuild_parameter.__defaults__
    # GLOBAL _rebuild_parameter, state (None, {'__defaults__': (1,)}), BUILD
    pkl = (b"\x80\x02ctorch._utils\n_rebuild_parameter\nN}X\x0c\x00\x00\x00__defaults__K\x01\x85s\x86b.")
    f = zip_checkpoint(tmp_path / "build.pt", pkl, {})
    refused(f, "refused to set state on a")
    assert safe_pickle._rebuild_parameter.__defaults__ == before


def test_refused_global_names_the_file(tmp_path):
    f = zip_checkpoint(tmp_path / "evil.pt", b"\x80\x02cos\nsystem\nX\x04\x00\x00\x00trueq\x00\x85R.", {})
    refused(f, "refused global 'os.system'")


def test_safetensors_files_import(tmp_path):
    from safetensors.torch import save_file

    model = build_model("grconvnet", "rgbd", channel_size=8)
    f = tmp_path / "published.safetensors"
    save_file({k: v.contiguous() for k, v in model.state_dict().items()}, str(f))
    out = import_checkpoint(f, "grconvnet", "rgbd", tmp_path / "imported")
    m2, *_ = load_checkpoint(out)
    for k, v in model.state_dict().items():
        assert torch.equal(m2.state_dict()[k], v)
    f.with_suffix(".bad.safetensors").write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{not json")
    refused(f.with_suffix(".bad.safetensors"), "cannot read safetensors")


# -- through the command, in a bounded process ----------------------------------------------------
def test_cli_exits_2_without_traceback_in_bounded_memory(tmp_path, run_semba):
    cases = {"seg.pt": segfault_pickle(tmp_path / "seg.pt")}
    f = tmp_path / "expand.pt"
    torch.save({"x": torch.zeros(1).expand(2 ** 34)}, f)
    cases["expand.pt"] = f
    s = Storage(0, 4)
    cases["dag.pt"] = zip_checkpoint(tmp_path / "dag.pt", dag_pickle(60, tensor(s, (4,), (1,))), {"0": floats(4)})
    cases["build.pt"] = zip_checkpoint(
        tmp_path / "build.pt", b"\x80\x02ctorch._utils\n_rebuild_parameter\nN}X\x0c\x00\x00\x00__defaults__K\x01"
        b"\x85s\x86b.", {})
    for name, path in cases.items():
        r = run_semba(["checkpoint", "import", str(path), "--arch", "grconvnet", "--modality", "rgbd",
                       "--out", str(tmp_path / f"out_{name}")])
        assert r.returncode == 2, (name, r.returncode, r.stderr[-800:])
        assert "semba: error:" in r.stderr and str(path) in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert not (tmp_path / f"out_{name}").exists()
