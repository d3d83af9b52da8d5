"""run_closed_loop's control periods in C: ``python -m rw_studies.compiled_loop`` builds it.

With the plant on its compiled backend and the compiled controller (or a Replay of one),
each control period of rw_studies.closed_loop is three things: a generated controller step, a
generated plant advance (the period's steps and the next readout) and the copying of a dozen
numbers between them and into the record row. Made from Python they cost more than the
library calls themselves; here a few lines of hand-written C make them, through the calls
the plant and the controller bind to their own buffers (MotorcyclePlant.period_calls,
CompiledRollController.step_calls), so nothing is generated twice and the arithmetic is the
libraries' own: the rows are the Python loop's bit for bit (tests/test_closed_loop.py).
Measured: docs/performance-log.md "Compiled loop".

The library (``libclosed_loop.so``, built by ``make setup``; gcc at build time only) is looked
up at ``$RW_LOOP_LIBRARY``, else in rw_studies' share directory (ament index), and refused when
built from another text of this module.
"""

from __future__ import annotations

import ctypes
import pathlib
import sys
import tempfile

import numpy as np

from rw_common.generated_code import (LibraryMissing, build_command, compile_library, library_path,
                                     load_signed_library, signature_function, source_signature)
from rw_common.timeseries import CHANNELS
from rw_contract.readout import LOOP_FIELDS
from rw_controller_node.compiled_controller import INPUT, OUTPUT

LIBRARY_NAME = "libclosed_loop.so"
LIBRARY_ENV = "RW_LOOP_LIBRARY"
DEMAND = ("steer_angle_demand_rad", "steer_torque_demand_n_m", "steer_torque_direct", "speed_demand_m_s")
"""A sample's rider demand as the loop takes it (RiderDemand's numbers, INPUT's order)."""
_C = r"""
/* rw_studies.compiled_loop: control periods first..stop-1 of run_closed_loop. Sample i: the
   controller's input from the plant's loop block (LOOP_FIELDS), the time and the rider's demand;
   its step (or row i of a replayed OUTPUT table); the record row; then, if i < last, the
   plant's advance with the output's torques (it writes the next loop block). */
typedef long long rw_int;
typedef int (*rw_function)(const double** arg, double** res, rw_int* iw, double* w, int mem);
typedef struct { rw_function fn; const double** arg; double** res; rw_int* iw; double* w; } rw_call;
typedef struct {
  rw_call plant[2];         /* rw_advance from state buffer 0, from 1 */
  double* torques;          /* their torques (3) */
  const double* loop;       /* their readout's loop block (13) */
  rw_int plant_current, plant_flip;
  rw_call controller[2];    /* rw_controller_step from state buffer 0, from 1; fn 0: replay */
  double* input;            /* its INPUT (14; the mode is set) */
  const double* output;     /* its OUTPUT (12) */
  rw_int controller_current;
  const double* replay;     /* OUTPUT rows, one per sample (replay) */
  const double* time_s;     /* one per sample */
  const double* demand;     /* DEMAND rows, one per sample */
  double* rows;             /* rows of CHANNELS (closed_loop.ROW), one per sample */
} rw_loop;

#define RW_CALL(c) ((c).fn((c).arg, (c).res, (c).iw, (c).w, 0))

int rw_loop_run(rw_loop* s, rw_int first, rw_int stop, rw_int last) {
  rw_int i, k;
  for (i = first; i < stop; ++i) {
    const double* m = s->loop;
    const double* d = s->demand + 4 * i;
    const double* o = s->replay + 12 * i;
    double* r = s->rows + 19 * i;
    if (s->controller[0].fn) {
      s->input[0] = s->time_s[i];
      for (k = 0; k < 8; ++k) s->input[1 + k] = m[k];
      for (k = 0; k < 4; ++k) s->input[9 + k] = d[k];
      if (RW_CALL(s->controller[s->controller_current])) return 1;
      s->controller_current ^= 1;
      o = s->output;
    }
    r[0] = s->time_s[i]; r[1] = m[8]; r[2] = m[9]; r[3] = m[0]; r[4] = o[4]; r[5] = m[3]; r[6] = m[4];
    r[7] = m[6]; r[8] = d[0]; r[9] = m[5]; r[10] = o[0]; r[11] = o[9]; r[12] = o[0] * m[5]; r[13] = o[1];
    r[14] = o[2]; r[15] = m[10]; r[16] = m[11]; r[17] = m[12]; r[18] = o[3];
    if (i < last) {
      s->torques[0] = o[0]; s->torques[1] = o[1]; s->torques[2] = o[2];
      if (RW_CALL(s->plant[s->plant_current])) return 1;
      s->plant_current ^= s->plant_flip;
    }
  }
  return 0;
}
"""
_LAYOUT = (LOOP_FIELDS, INPUT, OUTPUT, DEMAND, CHANNELS)
assert INPUT[1:9] == LOOP_FIELDS[0:8] and INPUT[9:13] == DEMAND and len(INPUT) == 14, \
    "compiled_controller.INPUT changed: update the loop's input copy"
assert (len(LOOP_FIELDS), len(OUTPUT), len(CHANNELS)) == (13, 12, 19), "a layout changed: update the loop's C"


class _Call(ctypes.Structure):
    _fields_ = [(name, ctypes.c_void_p) for name in ("fn", "arg", "res", "iw", "w")]


class _Loop(ctypes.Structure):
    _fields_ = [("plant", _Call * 2), ("torques", ctypes.c_void_p), ("loop", ctypes.c_void_p),
                ("plant_current", ctypes.c_longlong), ("plant_flip", ctypes.c_longlong),
                ("controller", _Call * 2), ("input", ctypes.c_void_p), ("output", ctypes.c_void_p),
                ("controller_current", ctypes.c_longlong), ("replay", ctypes.c_void_p),
                ("time_s", ctypes.c_void_p), ("demand", ctypes.c_void_p), ("rows", ctypes.c_void_p)]


def signature() -> str:
    """Hash of this module's text and the layouts the library must carry."""
    return source_signature(_LAYOUT, (pathlib.Path(__file__).resolve(),))


def default_library_path() -> pathlib.Path:
    """$RW_LOOP_LIBRARY, else share/rw_studies/compiled/libclosed_loop.so of the ament index."""
    return library_path("rw_studies", LIBRARY_NAME, LIBRARY_ENV)


def load_library(path: pathlib.Path | None = None) -> ctypes.CDLL:
    """The loop library (LibraryMissing when missing or stale)."""
    lib = load_signed_library(path or default_library_path(), "rw_loop_signature", signature(),
                              "python -m rw_studies.compiled_loop")
    lib.rw_loop_run.restype = ctypes.c_int
    lib.rw_loop_run.argtypes = (ctypes.POINTER(_Loop), *(ctypes.c_longlong,) * 3)
    return lib


class CompiledLoop:
    """The C loop bound to one plant, one controller (or replayed OUTPUT rows) and one run's arrays."""

    def __init__(self, lib: ctypes.CDLL, plant_calls, controller_calls, replay: np.ndarray | None,
                 time_s: np.ndarray, demand: np.ndarray) -> None:
        """Bind the loop; it runs with ``run``.

        ``plant_calls``: MotorcyclePlant.period_calls; ``controller_calls``: step_calls() or None
        with ``replay`` (OUTPUT rows); ``time_s`` and ``demand`` (DEMAND rows): one per sample.
        """
        n = len(time_s)
        self.rows = np.zeros((n, len(CHANNELS)))
        self._keep = [np.ascontiguousarray(a, dtype=float) for a in (time_s, demand)]
        s = _Loop()
        s.plant = (_Call * 2)(*(_Call(*c) for c in plant_calls.calls))
        s.torques, s.loop = plant_calls.torques.ctypes.data, plant_calls.loop.ctypes.data
        s.plant_current, s.plant_flip = plant_calls.current, plant_calls.flip
        if controller_calls is not None:
            calls, inputs, outputs, current = controller_calls
            s.controller = (_Call * 2)(*(_Call(*c) for c in calls))
            s.input, s.output, s.controller_current = inputs.ctypes.data, outputs.ctypes.data, current
            self._keep += [inputs, outputs]
        else:
            self._keep.append(np.ascontiguousarray(replay, dtype=float))
            s.replay = self._keep[-1].ctypes.data
        s.time_s, s.demand = self._keep[0].ctypes.data, self._keep[1].ctypes.data
        s.rows = self.rows.ctypes.data
        self._loop, self._lib, self._n = s, lib, n

    def run(self, first: int, stop: int) -> None:
        """Samples first..stop-1 (and the advance after each but the run's last)."""
        if self._lib.rw_loop_run(ctypes.byref(self._loop), first, stop, self._n - 1):
            raise RuntimeError("compiled loop: a generated function failed")

    @property
    def plant_current(self) -> int:
        """The plant's state buffer after the samples run so far."""
        return self._loop.plant_current

    @property
    def controller_current(self) -> int:
        """The controller's state buffer after the samples run so far."""
        return self._loop.controller_current


def build(target: pathlib.Path, compiler: str = "gcc") -> pathlib.Path:
    """Compile the loop into ``target`` (a .so path); returns it."""
    with tempfile.TemporaryDirectory(prefix="rw_closed_loop_") as tmp:
        source = pathlib.Path(tmp) / "closed_loop.c"
        source.write_text("#define CASADI_SYMBOL_EXPORT\n" + _C + signature_function("rw_loop_signature",
                                                                                      signature()))
        return compile_library(source, target, compiler)


def is_current(target: pathlib.Path) -> bool:
    """True when ``target`` loads and carries this module's signature."""
    try:
        load_library(target)
    except LibraryMissing:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    """Command line: build the library unless it is current (make setup runs this)."""
    return build_command("rw_studies.compiled_loop", __doc__.splitlines()[0], default_library_path,
                         is_current, build, "run_closed_loop runs its periods in Python", argv)


if __name__ == "__main__":
    sys.exit(main())
