"""Generate and build the compiled roll controller: ``python -m rw_controller_node.controller_codegen``.

Writes C for ``rw_controller_step(x, i, p) -> (x_next, out)`` (symbolic_controller.step, the
layouts of compiled_controller) with CasADi's code generator and compiles it with gcc into
``libroll_controller.so`` carrying the sources' signature. CasADi and gcc are needed here only.

Why (measured: docs/plant.md "Speed"; design: docs/architecture.md "Compiled controller"):
RollController.step is some 40 small Python functions per control period, the largest share
of the in-process loop's time once the plant is compiled; the generated step is one C call.
"""

from __future__ import annotations

import pathlib
import sys
import tempfile

import casadi as ca

from rw_common.generated_code import LibraryMissing, build_command, compile_library, signature_function
from rw_controller_node import compiled_controller as cc
from rw_controller_node import symbolic_controller


def generate(out_dir: pathlib.Path) -> pathlib.Path:
    """Write the C source into ``out_dir``; returns its path."""
    x, i, p = (ca.SX.sym(name, len(layout))
               for name, layout in (("x", cc.STATE), ("i", cc.INPUT), ("p", cc.PARAMS)))
    x_next, out = symbolic_controller.step(x, i, p)
    gen = ca.CodeGenerator("roll_controller.c", {"with_header": False})
    gen.add(ca.Function("rw_controller_step", [x, i, p], [x_next, out]))
    gen.generate(str(out_dir) + "/")
    source = out_dir / "roll_controller.c"
    with source.open("a") as f:
        f.write(signature_function("rw_controller_signature", cc.signature()))
    return source


def build(target: pathlib.Path, compiler: str = "gcc") -> pathlib.Path:
    """Generate and compile the library into ``target`` (a .so path); returns it."""
    with tempfile.TemporaryDirectory(prefix="rw_controller_codegen_") as tmp:
        return compile_library(generate(pathlib.Path(tmp)), target, compiler)


def is_current(target: pathlib.Path) -> bool:
    """True when ``target`` loads and carries the signature of these sources."""
    try:
        cc.load_library(target)
    except LibraryMissing:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    """Command line: build the library unless it is current (make setup runs this)."""
    return build_command("rw_controller_node.controller_codegen", __doc__.splitlines()[0],
                         cc.default_library_path, is_current, build,
                         "the studies run RollController in Python", argv)


if __name__ == "__main__":
    sys.exit(main())
