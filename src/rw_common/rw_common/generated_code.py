"""Libraries of CasADi-generated C at run time, and the one way they are compiled.

A generator (rw_sim_node.plant_codegen, rw_controller_node.controller_codegen) writes C and
builds it with ``compile_library`` at ``make setup``; a package's run-time module loads it with
``load_signed_library``, which refuses a library whose signature (a hash of the generating
sources and layouts, returned by the library's own ``<prefix>_signature()``) is not the one
these sources give, so an edit never runs stale code. ``GeneratedFunction`` binds one generated
function to fixed numpy buffers. numpy and ctypes only: no CasADi, no compiler at run time.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import os
import pathlib
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterable, Sequence

import numpy as np

CFLAGS = ("-O3", "-fPIC", "-shared", "-fno-fast-math", "-ffp-contract=off", "-fno-math-errno")
"""IEEE arithmetic as Python's (no fast-math, no fused multiply-add), so the parity tests hold to rounding."""
ISA_FLAGS = {"avx": "-mavx"}
"""CPU features (/proc/cpuinfo flags) used where the building CPU has them, with their gcc flag.
AVX: the same arithmetic VEX-encoded, 11 % less CPU per control period of the plant and the
same results bit for bit (docs/performance-log.md "Compiled loop"). A library records them
(``rw_isa()``) and is refused on a CPU without them."""
ISA_SYMBOL = "rw_isa"

_LOADED: dict[str, ctypes.CDLL] = {}


class LibraryMissing(RuntimeError):
    """No usable generated library (missing, stale or not loadable); the text says which and why."""


def source_signature(layouts: object, sources: Iterable[pathlib.Path]) -> str:
    """Hash of ``repr(layouts)``, the compiler flags and the bytes of the generating ``sources``."""
    digest = hashlib.sha256(repr((layouts, CFLAGS, ISA_FLAGS)).encode())
    for path in sources:
        digest.update(path.read_bytes())
    return digest.hexdigest()[:32]


def signature_function(symbol: str, value: str) -> str:
    """C text of the exported ``const char* symbol(void)`` returning ``value`` (appended to a source)."""
    return f'\nCASADI_SYMBOL_EXPORT const char* {symbol}(void) {{ return "{value}"; }}\n'


def library_path(package: str, name: str, env: str) -> pathlib.Path:
    """``$env``, else ``share/<package>/compiled/<name>`` of the ament index (LibraryMissing if neither)."""
    if os.environ.get(env):
        return pathlib.Path(os.environ[env])
    try:
        from ament_index_python.packages import get_package_share_directory
        share = pathlib.Path(get_package_share_directory(package))
    except (ImportError, LookupError, ValueError) as exc:   # PackageNotFoundError is a KeyError
        raise LibraryMissing(f"{package}'s share directory is not on the ament index ({exc}); "
                             f"source install/setup.bash or set {env}") from None
    return share / "compiled" / name


def build_command(prog: str, description: str, default_target: Callable[[], pathlib.Path],
                  is_current: Callable[[pathlib.Path], bool], build: Callable[[pathlib.Path, str], object],
                  without: str, argv: list[str] | None = None) -> int:
    """A generator's command line: build the library unless it is current (``make setup`` runs it).

    ``without``: what runs instead when there is no compiler (said on stderr, exit 3).
    """
    name = prog.rsplit(".", 1)[-1]
    parser = argparse.ArgumentParser(prog=f"python -m {prog}", description=description)
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="library path (default: its environment variable, else "
                             "share/<package>/compiled/ on the ament index)")
    parser.add_argument("--force", action="store_true", help="rebuild even when the library is current")
    parser.add_argument("--compiler", default="gcc", help="C compiler (default gcc)")
    args = parser.parse_args(argv)
    target = args.out or default_target()
    if not args.force and is_current(target):
        print(f"{name}: {target} is current")
        return 0
    if shutil.which(args.compiler) is None:
        print(f"{name}: compiler {args.compiler!r} not found: the library is not built and {without} "
              "(install gcc and rerun make setup)", file=sys.stderr)
        return 3
    build(target, args.compiler)
    print(f"{name}: built {target}")
    return 0


def cpu_features() -> frozenset[str]:
    """The flags of this CPU (/proc/cpuinfo) that ISA_FLAGS knows; empty off Linux or off x86-64."""
    try:
        text = pathlib.Path("/proc/cpuinfo").read_text()
    except OSError:
        return frozenset()
    lines = (line for line in text.splitlines() if line.startswith("flags"))
    flags = next((line.split(":", 1)[1].split() for line in lines), [])
    return frozenset(flags) & frozenset(ISA_FLAGS)


def compile_library(source: pathlib.Path, target: pathlib.Path, compiler: str = "gcc") -> pathlib.Path:
    """Compile ``source`` into the shared library ``target`` (written whole, then renamed).

    With the ISA_FLAGS of this CPU, and ``rw_isa()`` returning their names (comma-separated).
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_suffix(".so.partial")
    features = sorted(cpu_features())
    isa = target.with_suffix(".isa.c")
    isa.write_text(f'const char* {ISA_SYMBOL}(void) {{ return "{",".join(features)}"; }}\n')
    try:
        subprocess.run([compiler, *CFLAGS, *(ISA_FLAGS[f] for f in features), "-o", str(partial), str(source),
                        str(isa), "-lm"], check=True)
    finally:
        isa.unlink()
    partial.replace(target)
    return target


def load_signed_library(path: pathlib.Path, symbol: str, wanted: str, builder: str) -> ctypes.CDLL:
    """The library at ``path``, loaded once per process, if ``symbol()`` returns ``wanted``.

    ``builder``: the command that builds it, named in the LibraryMissing text.
    """
    key = str(path)
    if key in _LOADED:
        return _LOADED[key]
    if not path.exists():
        raise LibraryMissing(f"{path} does not exist (built by `make setup`: {builder}; needs gcc)")
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:
        raise LibraryMissing(f"{path} cannot be loaded: {exc}") from None
    getattr(lib, symbol).restype = ctypes.c_char_p
    found = getattr(lib, symbol)().decode()
    if found != wanted:
        raise LibraryMissing(f"{path} is stale (built from sources {found}, these are {wanted}); "
                             f"rebuild it with `make setup`")
    isa = getattr(lib, ISA_SYMBOL)
    isa.restype = ctypes.c_char_p
    lacking = set(filter(None, isa().decode().split(","))) - cpu_features()
    if lacking:
        raise LibraryMissing(f"{path} is built for CPU features this CPU lacks "
                             f"({', '.join(sorted(lacking))}); rebuild it here with `make setup`")
    _LOADED[key] = lib
    return lib


class GeneratedFunction:
    """One generated CasADi function with fixed argument and result buffers (ctypes, no copies)."""

    def __init__(self, lib: ctypes.CDLL, name: str, args: Sequence[np.ndarray],
                 results: Sequence[np.ndarray]) -> None:
        """Bind function ``name`` of ``lib`` to the arrays ``args`` and ``results`` (kept alive here)."""
        fn = getattr(lib, name)
        sizes = [ctypes.c_longlong() for _ in range(4)]
        getattr(lib, f"{name}_work")(*(ctypes.byref(s) for s in sizes))
        n_arg, n_res, n_iw, n_w = (s.value for s in sizes)
        self._keep = (list(args), list(results))
        self._iw = np.zeros(max(n_iw, 1), dtype=np.int64)
        self._w = np.zeros(max(n_w, 1))
        self._arg = (ctypes.c_void_p * max(n_arg, 1))(*(a.ctypes.data for a in args))
        self._res = (ctypes.c_void_p * max(n_res, 1))(*(r.ctypes.data for r in results))
        # no argtypes, ctypes objects made once, no result: 5.9 against 7.5 thousand instructions
        # a call with argtypes and int addresses (callgrind, 40000 calls of a constant function
        # of the plant library)
        fn.restype = None
        addresses = (ctypes.addressof(self._arg), ctypes.addressof(self._res), self._iw.ctypes.data,
                     self._w.ctypes.data)
        self._argv = (*(ctypes.c_void_p(a) for a in addresses), ctypes.c_int(0))
        self._fn = fn

    def __call__(self) -> None:
        """Run the function on the bound buffers (the generated functions never fail)."""
        self._fn(*self._argv)

    def address(self) -> tuple[int, int, int, int, int]:
        """(function, arg, res, iw, w) addresses: the call as bound, for rw_studies.compiled_loop."""
        return (ctypes.cast(self._fn, ctypes.c_void_p).value, *(a.value for a in self._argv[:4]))
