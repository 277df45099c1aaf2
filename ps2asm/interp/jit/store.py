"""Compiled kernels on disk, named by a hash of everything their code depends on.

A kernel is built once: its generated source is written to ``<cache>/jit/k_<key>.py`` and
imported, numba compiles its one C function (``codegen.KERNEL_ARGS``), and the machine code
is written beside it as ``k_<key>.kernel`` (a header line with its symbol, its
``_S`` rows, its sampling arrays' types, the symbols it links against and the object's
SHA-256, then the object file).  Every later load, in this process or another, reads that
file and hands the object to LLVM's MCJIT through llvmlite, then calls the function
through ctypes (which releases the GIL): numba is neither imported nor asked to type
anything again.

Why not numba's ``cache=True``: loading a cached numba function initialises numba's typing
and target contexts (all their registries) and compiles the NRT helpers, about 0.3 s of
CPU, after numba's import (0.3-1.3 s); llvmlite alone imports in about 0.1 s and links the
object in about 10 ms.

Files are written under a temporary name and renamed (a reader never sees half a file); a
kernel file that does not check out (bad header, wrong length or hash: truncated, tampered,
another version's) is built again, never trusted.  The key hashes the generated source
(the program, its register layout and the profile rules are all in it), the format and
profile names, the ps2asm version, the source of this package (a changed generator gives
new files), the numba and llvmlite versions and numba's code-generation settings, and the
host CPU (the machine code is the host's).  ``PS2ASM_CACHE_DIR`` names the cache
directory; otherwise it is the parser's (``$XDG_CACHE_HOME/ps2asm`` or ``~/.cache/ps2asm``),
and a temporary directory when neither can be made.
"""
from __future__ import annotations

import ctypes
import hashlib
import importlib.metadata
import importlib.util
import json
import os
import re
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ...parser.grammar import cache_dir
from .codegen import BLOCK

_PACKAGE = Path(__file__).resolve().parent
_MAGIC = b"ps2asm-jit-kernel 1\n"
# numba's settings that change the machine code it makes
_NUMBA_SETTINGS = ("NUMBA_OPT", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES", "NUMBA_LOOP_VECTORIZE",
                   "NUMBA_SLP_VECTORIZE", "NUMBA_ENABLE_AVX", "NUMBA_BOUNDSCHECK")
_I64 = ctypes.c_int64
_PTR = ctypes.c_void_p
# codegen.KERNEL_ARGS as C types: four counts, then (pointer, leading size) x 4, then _S
_CTYPES = (_I64, _I64, _I64, _I64, _PTR, _I64, _PTR, _I64, _PTR, _I64, _PTR, _I64, _PTR)


class KernelFileError(Exception):
    """A kernel file on disk that does not check out (it is built again)."""


@dataclass
class Kernel:
    """One loaded kernel: ``kernel(seg, start, stop, temps, inputs, consts, outputs, block)``
    runs segment ``seg`` on lanes [start, stop) (codegen.KERNEL_ARGS); ``block`` is the
    caller's (slots, BLOCK) buffer, one per concurrent call."""

    function: Callable[..., None]
    slots: int
    dtype: np.dtype[Any]   # of the register arrays: the registers' storage dtype
    owner: Any   # the execution engine holding the machine code: alive as long as this
    extras: tuple[tuple[str, str, int], ...] = ()   # sampling's arrays: name, dtype, ndim

    def __call__(self, seg: int, start: int, stop: int, temps: np.ndarray,
                 inputs: np.ndarray, consts: np.ndarray, outputs: np.ndarray,
                 block: np.ndarray, *more: np.ndarray) -> None:
        n = temps.shape[2]
        # the C function trusts its arguments: a wrong one would corrupt memory, so check
        for a, shape in ((temps, (temps.shape[0], 4, n)), (inputs, (inputs.shape[0], 4, n)),
                         (consts, (consts.shape[0], 4)), (outputs, (outputs.shape[0], 4, n)),
                         (block, (self.slots, BLOCK))):
            if a.dtype != self.dtype or not a.flags.c_contiguous or a.shape != shape:
                raise ValueError(f"kernel argument of shape {a.shape}, {a.dtype}: expected "
                                 f"{shape} {self.dtype}, C-contiguous")
        if not 0 <= start <= stop <= n:
            raise ValueError(f"lanes [{start}, {stop}) of {n}")
        if len(more) != len(self.extras):
            raise ValueError(f"{len(more)} sampling arrays, expected {len(self.extras)}")
        tail: list[int] = []
        for a, (name, dtype, ndim) in zip(more, self.extras):
            if a.dtype != np.dtype(dtype) or a.ndim != ndim or not a.flags.c_contiguous:
                raise ValueError(f"kernel argument {name} of shape {a.shape}, {a.dtype}: "
                                 f"expected {ndim} dimensions of {dtype}, C-contiguous")
            tail += [a.ctypes.data, *a.shape]
        self.function(seg, start, stop, n, temps.ctypes.data, temps.shape[0],
                      inputs.ctypes.data, inputs.shape[0], consts.ctypes.data, consts.shape[0],
                      outputs.ctypes.data, outputs.shape[0], block.ctypes.data, *tail)


_loaded: dict[str, Kernel] = {}


def cache_root() -> Path:
    """The directory the kernels go in (made if need be)."""
    env = os.environ.get("PS2ASM_CACHE_DIR")
    base = Path(env) if env else cache_dir()
    for candidate in ([base / "jit"] if base is not None else []) + [_temporary()]:
        try:
            candidate.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(candidate, os.W_OK):
            return candidate
    return _temporary()


@cache
def _temporary() -> Path:
    return Path(tempfile.mkdtemp(prefix="ps2asm-jit-"))


@cache
def ps2asm_version() -> str:
    """The package version, read from the one place it is written (ps2asm/__init__.py;
    the package itself sits above this layer, so it is read, not imported)."""
    text = (_PACKAGE.parents[1] / "__init__.py").read_text(encoding="utf-8")
    found = re.search(r'^__version__ = "([^"]+)"', text, re.M)
    return found.group(1) if found else "unknown"


@cache
def _generator_digest() -> str:
    h = hashlib.sha256()
    for path in sorted(_PACKAGE.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


@cache
def _toolchain() -> str:
    """numba's and llvmlite's versions and settings and the host CPU (without numba)."""
    ll = _llvm()
    parts = [importlib.metadata.version("numba"), importlib.metadata.version("llvmlite"),
             ll.get_process_triple(), ll.get_host_cpu_name(),
             ll.get_host_cpu_features().flatten()]
    parts += [f"{name}={os.environ.get(name, '')}" for name in _NUMBA_SETTINGS]
    return "\n".join(parts)


def kernel_key(source: str, format_name: str, profile_name: str,
               version: str | None = None) -> str:
    """The cache key of one generated module (``version`` defaults to ps2asm's)."""
    h = hashlib.sha256()
    for part in (version if version is not None else ps2asm_version(), _toolchain(),
                 _generator_digest(), format_name, profile_name, source):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:32]


def kernel_path(key: str) -> Path:
    """The generated source of ``key``."""
    return cache_root() / f"k_{key}.py"


def object_path(key: str) -> Path:
    """The machine code of ``key`` (with its header)."""
    return cache_root() / f"k_{key}.kernel"


def is_loaded(key: str) -> bool:
    """Whether the kernel for ``key`` is already loaded in this process."""
    return key in _loaded


def load_module(source: str, key: str) -> tuple[Kernel, bool]:
    """(the kernel for ``key``, whether it was loaded from the disk cache, not built)."""
    if key in _loaded:
        return _loaded[key], True
    path = kernel_path(key)
    same_source = path.is_file() and path.read_text(encoding="utf-8") == source
    kernel = None
    if same_source:
        try:
            kernel = _link(*read_kernel_file(object_path(key)))
        except (OSError, KernelFileError):
            kernel = None   # missing or damaged: built again below
    cached = kernel is not None
    if kernel is None:
        if not same_source:
            _write(path, source.encode("utf-8"))
        obj, header = _build(key, path)
        _write(object_path(key), _MAGIC + json.dumps(header).encode() + b"\n" + obj)
        kernel = _link(obj, header)
    _loaded[key] = kernel
    return kernel, cached


def read_kernel_file(path: Path) -> tuple[bytes, dict[str, Any]]:
    """(object code, header) of a kernel file; KernelFileError unless it checks out."""
    data = path.read_bytes()
    if not data.startswith(_MAGIC):
        raise KernelFileError(f"{path.name}: not a kernel file of this version")
    line, sep, obj = data[len(_MAGIC):].partition(b"\n")
    try:
        header = json.loads(line)
        ok = sep and isinstance(header, dict) and header.get("size") == len(obj) and \
            header.get("sha256") == hashlib.sha256(obj).hexdigest() and \
            isinstance(header.get("symbol"), str) and isinstance(header.get("slots"), int) \
            and isinstance(header.get("undefined"), list) and \
            header.get("dtype") in ("float32", "float64") and \
            isinstance(header.get("extras"), list) and \
            all(isinstance(e, list) and len(e) == 3 for e in header["extras"])
    except ValueError:
        ok = False
    if not ok:
        raise KernelFileError(f"{path.name}: damaged (header, length or hash)")
    return obj, header


def _write(path: Path, data: bytes) -> None:
    # written once under its final name by a rename: a reader sees all of it or nothing
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".k_", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _build(key: str, path: Path) -> tuple[bytes, dict[str, Any]]:
    """Import the generated module (numba compiles ``kernel`` there) and take its machine
    code: (object, header)."""
    name = f"ps2asm_jit_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None  # a .py file always has a loader
    module: ModuleType = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[name]   # what is kept is the machine code, not the module
    library = module.kernel._library
    try:   # the object numba's MCJIT made (numba keeps it for its own cache)
        obj = bytes(library._get_compiled_object())
    except (ValueError, RuntimeError):   # not kept: made again from the optimised module
        obj = bytes(library._codegen._tm.emit_object(library._final_module))
    undefined = sorted({f.name for f in library._final_module.functions if f.is_declaration
                        and not f.name.startswith("llvm.")} |
                       {g.name for g in library._final_module.global_variables
                        if g.is_declaration})
    dtype = str(np.dtype(module.F.dtype.name))   # the pointers' element type
    return obj, {"symbol": module.kernel.native_name, "slots": int(module.SLOTS),
                 "dtype": dtype, "extras": [list(e) for e in module.EXTRAS],
                 "undefined": undefined, "size": len(obj),
                 "sha256": hashlib.sha256(obj).hexdigest()}


def _link(obj: bytes, header: dict[str, Any]) -> Kernel:
    """The object in a new MCJIT engine: its function as a ctypes callable."""
    ll = _llvm()
    target = ll.Target.from_default_triple()
    # (making an engine makes the process's own symbols, Python's C API, searchable)
    engine = ll.create_mcjit_compiler(ll.parse_assembly(""), target.create_target_machine())
    missing = [s for s in header["undefined"]
               if s not in _RUNTIME and not ll.address_of_symbol(s)]
    if missing:   # MCJIT would abort the process on an unresolved symbol: refuse first
        raise KernelFileError(f"unresolved symbols {', '.join(missing[:4])}")
    engine.add_module(ll.parse_assembly(_RUNTIME_IR))
    engine.add_object_file(ll.ObjectFileRef.from_data(obj))
    engine.finalize_object()
    address = engine.get_function_address(header["symbol"])
    if not address:
        raise KernelFileError(f"no symbol {header['symbol']}")
    extras = tuple((str(name), str(dtype), int(ndim)) for name, dtype, ndim in header["extras"])
    tail = [t for _, _, ndim in extras for t in (_PTR, *(_I64,) * ndim)]
    function = ctypes.CFUNCTYPE(None, *_CTYPES, *tail)(address)
    return Kernel(function, header["slots"], np.dtype(header["dtype"]), engine, extras)


@cache
def _llvm() -> Any:
    import llvmlite.binding as ll  # heavy-ish (0.1 s): only when a kernel is keyed
    ll.initialize_native_target()
    ll.initialize_native_asmprinter()
    return ll


# numba's C helpers that a C function's error path names: numba keeps them in its own
# extension modules, unexported, so they are written here.  The GIL pair is numba's
# (_helperlib.c: PyGILState_STATE is a C int); the kernels' arrays are carray views with
# no meminfo, so NRT never frees one and the destructor call is unreachable (a trap, not
# a silent no-op, if that ever changed)
_RUNTIME = ("numba_gil_ensure", "numba_gil_release", "NRT_MemInfo_call_dtor")
_RUNTIME_IR = """
declare i32 @PyGILState_Ensure()
declare void @PyGILState_Release(i32)
declare void @llvm.trap()
define void @numba_gil_ensure(ptr %state) {
  %v = call i32 @PyGILState_Ensure()
  store i32 %v, ptr %state
  ret void
}
define void @numba_gil_release(ptr %state) {
  %v = load i32, ptr %state
  call void @PyGILState_Release(i32 %v)
  ret void
}
define void @NRT_MemInfo_call_dtor(ptr %mi) {
  call void @llvm.trap()
  unreachable
}
"""
