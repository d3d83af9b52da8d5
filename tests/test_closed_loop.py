"""rw_studies.closed_loop: its periods in C (rw_studies.compiled_loop) against the same loop in Python.

The loop in C runs where the plant is the compiled motorcycle and the controller the compiled
one or a Replay; the Python loop is the reference it must equal bit for bit: every channel,
the plant's state and time after the run, the controller's next output, what a plant readout
says after it. Without its library run_closed_loop says so once and runs in Python.
"""

import dataclasses

import numpy as np
import pytest

from rw_controller_node.compiled_controller import CompiledRollController
from rw_controller_node.controller import ControllerConfig
from rw_rider_node.scenarios import load_scenario
from rw_sim_node.motorcycle import MotorcyclePlant
from rw_studies import closed_loop, compiled_loop
from rw_studies.settings import StudySettings

STUDY = StudySettings.load("manoeuvre")
RUN_S = 3.0                    # the throw and the start of the steer ramp


@pytest.fixture(scope="module")
def plant():
    plant = MotorcyclePlant.from_config(STUDY.plant_config, STUDY.vehicle_config)
    assert plant.backend == "compiled"
    return plant


def _config():
    return ControllerConfig.from_config(STUDY.controller_config)


def _run(plant, controller, rider, in_c: bool, monkeypatch, physics_dt_s=None, progress=None):
    """One run from the trim, the loop in C or forced into Python; (channels, state, time)."""
    monkeypatch.setattr(closed_loop, "_LOOP", [] if in_c else [None])
    plant.reset()
    out = closed_loop.run_closed_loop(plant, controller, rider, RUN_S, physics_dt_s or STUDY.physics_dt_s,
                                      STUDY.control_dt_s, progress)
    assert (closed_loop._LOOP[0] is not None) == in_c, "the loop in C did not run (library missing?)"
    return out, plant.get_state(), plant.time_s


def _same(a, b) -> None:
    channels, state, time_s = a
    assert set(channels) == set(b[0])
    for name in channels:
        assert np.array_equal(channels[name], b[0][name]), name
    for x, y in zip(state, b[1]):
        assert np.array_equal(x, y)
    assert time_s == b[2]


@pytest.mark.parametrize("scenario", [STUDY.scenario, "lane_change"])
def test_the_loop_in_c_is_the_python_loop_bit_for_bit(plant, scenario, monkeypatch):
    """The compiled controller in the loop: channels, final state and time; then both go on alike."""
    rider = load_scenario(scenario)
    controllers = [CompiledRollController(_config()) for _ in range(2)]
    reports = []
    runs = [_run(plant, c, rider, in_c, monkeypatch, progress=lambda *a: reports.append(a))
            for c, in_c in zip(controllers, (True, False))]
    _same(*runs)
    assert reports and reports[-1][0] == pytest.approx(RUN_S)
    measured = [0.1] * 8
    after = [c.step_values(RUN_S + 0.002, measured, rider.demand(RUN_S)) for c in controllers]
    assert after[0] == after[1], "the controller's state after the run"


def test_after_the_loop_in_c_the_plant_reads_out_as_after_python(plant, monkeypatch):
    """Readouts after the run (sensors, ground truth) and a further step: the same bit for bit."""
    rider = load_scenario(STUDY.scenario)
    seen = []
    for in_c in (True, False):
        _run(plant, CompiledRollController(_config()), rider, in_c, monkeypatch)
        readouts = (plant.sensors(), plant.ground_truth(), plant.loop_readout().copy())
        plant.step(STUDY.physics_dt_s, plant.torques)
        seen.append((*readouts, plant.get_state()))
    (s1, g1, l1, x1), (s2, g2, l2, x2) = seen
    assert s1 == s2 and g1 == g2 and np.array_equal(l1, l2)
    assert all(np.array_equal(a, b) for a, b in zip(x1, x2))


@pytest.mark.parametrize("with_demands", [True, False])
def test_a_replay_in_c_gives_the_recorded_run(plant, with_demands, monkeypatch):
    """A Replay of a run's outputs (and the demands it saw) reproduces that run in C."""
    rider = load_scenario(STUDY.scenario)
    outputs, demands = [], []
    controller = CompiledRollController(_config())

    class Recording:
        def step_values(self, time_s, measured, demand):
            demands.append(demand)
            outputs.append(controller.step_values(time_s, measured, demand))
            return outputs[-1]

    recorded = _run(plant, Recording(), rider, False, monkeypatch)
    replay = closed_loop.Replay(outputs, demands if with_demands else None)
    _same(_run(plant, replay, rider, True, monkeypatch), recorded)
    assert replay.i == len(outputs)


@pytest.mark.parametrize(("physics_dt_s", "substeps"), [(0.0005, 1), (0.002, 1), (0.002, 3)])
def test_periods_of_other_step_counts(plant, physics_dt_s, substeps, monkeypatch):
    """4 steps a period, 1 and 3 (odd: the state buffers swap each period), the last through substeps."""
    rider = load_scenario(STUDY.scenario)
    other = MotorcyclePlant(plant.params, dataclasses.replace(plant.options, substeps=substeps))
    runs = [_run(other, CompiledRollController(_config()), rider, in_c, monkeypatch,
                 physics_dt_s=physics_dt_s) for in_c in (True, False)]
    assert np.all(np.isfinite(runs[0][0]["roll_rad"]))
    _same(*runs)


def test_without_its_library_the_loop_runs_in_python_and_says_so(plant, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(compiled_loop.LIBRARY_ENV, str(tmp_path / "absent.so"))
    monkeypatch.setattr(closed_loop, "_LOOP", [])
    rider = load_scenario(STUDY.scenario)
    plant.reset()
    fallback = closed_loop.run_closed_loop(plant, CompiledRollController(_config()), rider, 0.1,
                                           STUDY.physics_dt_s, STUDY.control_dt_s)
    assert "compiled loop unavailable" in capsys.readouterr().err
    monkeypatch.delenv(compiled_loop.LIBRARY_ENV)
    monkeypatch.setattr(closed_loop, "_LOOP", [])
    plant.reset()
    in_c = closed_loop.run_closed_loop(plant, CompiledRollController(_config()), rider, 0.1,
                                       STUDY.physics_dt_s, STUDY.control_dt_s)
    assert all(np.array_equal(fallback[k], in_c[k]) for k in in_c)


def test_a_library_is_refused_on_a_cpu_without_the_features_it_was_built_with(tmp_path, monkeypatch):
    """The builder uses AVX where the building CPU has it, records it, and a CPU without it is refused."""
    from rw_common import generated_code

    if "avx" not in generated_code.cpu_features():
        pytest.skip("this CPU has no AVX: libraries are built without it")
    built = compiled_loop.build(tmp_path / "here.so")
    compiled_loop.load_library(built)                     # loads where it was built
    other = compiled_loop.build(tmp_path / "elsewhere.so")
    monkeypatch.setattr(generated_code, "cpu_features", lambda: frozenset())
    with pytest.raises(generated_code.LibraryMissing, match=r"CPU features this CPU lacks \(avx\)"):
        compiled_loop.load_library(other)
