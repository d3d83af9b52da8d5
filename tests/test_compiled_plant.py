"""The compiled plant backend against the Pinocchio reference, option by option.

For every plant option (disc and toroidal contact, lateral relaxation, both combined-slip
methods, linear tyres, suspension end stops, tyres off, a vehicle that is not x-z symmetric;
between them each of the library's three function sets runs): one force evaluation to 1e-12
relative, 1000 RK4 steps to 1e-10 and the paper's manoeuvre metrics to 1e-9; each integrator
over 1000 steps; readouts field by field. Both backends start from the same Pinocchio trim.
"""

import dataclasses
import pathlib

import numpy as np
import pytest

from rw_common import metrics
from rw_common.config import resolve_path
from rw_contract.signals import ActuatorTorques
from rw_controller_node.controller import RollController
from rw_rider_node.scenarios import load_scenario
from rw_sim_node import compiled_plant
from rw_sim_node.motorcycle import INTEGRATORS, MotorcyclePlant, PlantOptions
from rw_sim_node.tyre import load_tyre
from rw_description.vehicle_params import load_vehicle
from rw_studies.closed_loop import loop_sample, run_closed_loop
from rw_studies.settings import StudySettings

STUDY = StudySettings.load("manoeuvre")
TORQUES = ActuatorTorques(reaction_wheel_n_m=12.0, steer_n_m=1.5, drive_n_m=30.0)
MANOEUVRE_S = 5.0            # the steer ramp and the throw: every branch of the loop is exercised
OPTIONS = ("disc", "toroidal", "relaxation", "weighting", "linear", "stops", "no_tyres", "asymmetric")
VARIANT = {"disc": "configured", "stops": "configured", "asymmetric": "general"}
"""The library's function set each option runs (compiled_plant.VARIANTS); the others: symmetric."""


def _weighting_tyres(tmp_path: pathlib.Path, params):
    out = []
    for side, path in (("front", params.front_tyre_path), ("rear", params.rear_tyre_path)):
        file = tmp_path / f"{side}_weighting.yaml"
        file.write_text(f"extends: {resolve_path(path).resolve()}\ncombined: weighting\n")
        out.append(load_tyre(file))
    return tuple(out)


def _case(name: str, tmp_path: pathlib.Path):
    """(params, options, tyres) of option ``name`` on the manoeuvre's vehicle."""
    options = PlantOptions.from_config(STUDY.plant_config)
    params = load_vehicle(STUDY.vehicle_config)
    tyres = None
    if name == "toroidal":
        options = dataclasses.replace(options, geometry="toroidal")
    elif name == "relaxation":
        options = dataclasses.replace(options, lateral_relaxation=True)
    elif name == "weighting":
        tyres = _weighting_tyres(tmp_path, params)
    elif name == "linear":
        tyres = tuple(load_tyre(f"package://rw_description/config/tyre/linear_{s}.yaml")
                      for s in ("front", "rear"))
    elif name == "no_tyres":
        options = dataclasses.replace(options, tyres_enabled=False)
    elif name == "asymmetric":       # a lateral CoM offset: not x-z symmetric, the general functions
        body = params.main_body
        com = (body.com_m[0], 0.01, body.com_m[2])
        params = dataclasses.replace(params, main_body=dataclasses.replace(body, com_m=com))
    return params, options, tyres


def _pair(name: str, tmp_path: pathlib.Path):
    params, options, tyres = _case(name, tmp_path)
    compiled = MotorcyclePlant(params, dataclasses.replace(options, backend="compiled"), tyres)
    reference = MotorcyclePlant(params, dataclasses.replace(options, backend="pinocchio"), tyres)
    assert (compiled.backend, reference.backend) == ("compiled", "pinocchio")
    return compiled, reference


def _perturbed(plant: MotorcyclePlant, name: str):
    """A state off the trim: rates, a lean, lag states and (option stops) both suspensions beyond a stop."""
    q, v, z = plant.get_state()
    iq, iv = plant.mm.iq, plant.mm.iv
    v[3] += 0.2
    v[iv["steer"]] += 0.5
    v[iv["fork"]] += 0.1
    z[:] = (0.004, -0.003)
    if name == "stops":
        q[iq["fork"]] = plant.params.fork.travel_max_m + 0.004
        q[iq["swingarm"]] = plant.params.rear_suspension.angle_min_rad - 0.01
    return q, v, z


def _relative(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("name", OPTIONS)
def test_force_evaluation_matches_pinocchio(name, tmp_path):
    compiled, reference = _pair(name, tmp_path)
    assert compiled._compiled.variant == VARIANT.get(name, "symmetric")
    q, v, z = _perturbed(reference, name)
    _, a_ref, zdot_ref = reference.derivative(q, v, z, TORQUES)
    _, _, raw_ref = reference._evaluate(q, v, z, TORQUES)
    fext_ref = [reference._fext[w.joint].vector.copy() for w in reference.wheels]
    dyn = compiled._compiled
    dyn.set_torques(TORQUES.reaction_wheel_n_m, TORQUES.steer_n_m, TORQUES.drive_n_m)
    out = dyn.derivative(q, v, z)
    part = {key: out[s:s + n] for key, (s, n) in compiled_plant.DERIVATIVE.items()}
    assert _relative(part["a"], a_ref) <= 1e-12
    assert _relative(part["zdot"], zdot_ref) <= 1e-12
    if name != "no_tyres":
        assert _relative(part["fext"][0:12], np.concatenate(fext_ref)) <= 1e-12
        for i in range(2):
            assert _relative(part["contacts"][17 * i:17 * (i + 1)], raw_ref[i]) <= 1e-12
    else:
        assert not np.any(part["fext"][0:12]) and not np.any(part["contacts"])


@pytest.mark.parametrize("name", OPTIONS)
def test_thousand_rk4_steps_match_pinocchio(name, tmp_path):
    compiled, reference = _pair(name, tmp_path)
    state = _perturbed(reference, name)
    for plant in (compiled, reference):
        plant.set_state(*state)
        for _ in range(1000):
            plant.step(0.001, TORQUES)
    for x_c, x_r in zip(compiled.get_state(), reference.get_state()):
        assert np.max(np.abs(x_c - x_r) / np.maximum(1.0, np.abs(x_r))) <= 1e-10


@pytest.mark.parametrize("backend", ["compiled", "pinocchio"])
def test_advance_is_repeated_steps(backend, tmp_path):
    """advance(dt, torques, n), the loop's call, gives the states, time and loop readouts of n step() calls.

    On the compiled backend advance's readout comes from the same library call as its steps,
    step()'s from a call of its own; bit for bit the same, and new torques make it evaluate again.
    """
    params, options, tyres = _case("disc", tmp_path)
    options = dataclasses.replace(options, backend=backend, substeps=2)
    plants = [MotorcyclePlant(params, options, tyres) for _ in range(2)]
    state = _perturbed(plants[0], "disc")
    for plant in plants:
        plant.set_state(*state)
    for k in range(50):
        torques = dataclasses.replace(TORQUES, steer_n_m=TORQUES.steer_n_m * (k % 3))
        plants[0].advance(0.001, torques, 3)
        for _ in range(3):
            plants[1].step(0.001, torques)
        a, b = (plant.loop_readout() for plant in plants)
        assert (a is None and b is None) or np.array_equal(a, b), f"loop readout after period {k}"
    assert plants[0].time_s == plants[1].time_s and plants[0].torques == plants[1].torques
    for a, b in zip(plants[0].get_state(), plants[1].get_state()):
        assert np.array_equal(a, b)
    assert plants[0].sensors() == plants[1].sensors()
    if backend == "compiled":          # advance left its readout; other torques must not get it
        fresh, again = (plant._compiled for plant in plants)
        at_plant_torques = fresh.evaluate_readout().copy()
        again.set_state(*plants[1].get_state())         # nothing cached: evaluated anew
        for dyn in (fresh, again):
            dyn.set_torques(30.0, -2.0, 5.0)
        assert np.array_equal(fresh.evaluate_readout(), again.evaluate_readout())
        assert not np.array_equal(fresh.evaluate_readout(), at_plant_torques)


def test_function_sets_agree(tmp_path):
    """The configured set's periods are the symmetric set's bit for bit, the general set's to rounding.

    On the manoeuvre's own parameters, which have the constants of all three sets; torques
    varied each period. A set that cannot serve the parameters is refused by name.
    """
    compiled, _ = _pair("disc", tmp_path)
    lib, params = compiled_plant.load_library(compiled.model), compiled._compiled.params
    state = _perturbed(compiled, "disc")
    runs = {}
    for variant in compiled_plant.VARIANTS:
        dyn = compiled_plant.CompiledDynamics(lib, params, variant)
        dyn.set_state(*state)
        rows = []
        for k in range(200):
            dyn.set_torques(12.0 * np.sin(0.05 * k), 1.5 * np.cos(0.03 * k), 30.0)
            dyn.step("rk4", 0.001, 2, readout=True)
            rows.append(np.concatenate([dyn.states[dyn.current], dyn.loop, dyn.evaluate_readout()]))
        runs[variant] = np.array(rows)
    assert np.array_equal(runs["configured"], runs["symmetric"])
    scale = np.maximum(1.0, np.abs(runs["symmetric"]))
    assert np.max(np.abs(runs["general"] - runs["symmetric"]) / scale) <= 1e-10
    toroidal, _ = _pair("toroidal", tmp_path)
    with pytest.raises(ValueError, match="variant configured"):
        compiled_plant.CompiledDynamics(lib, toroidal._compiled.params, "configured")


def test_the_spin_free_sets_serve_axisymmetric_rotors_only(tmp_path):
    """A rotor whose inertia is not symmetric about its spin axis gets the general set (spin angles in)."""
    params, options, tyres = _case("disc", tmp_path)
    assert compiled_plant.axisymmetric_rotors(_pair("disc", tmp_path)[0]._compiled.params)
    wheel = params.front_wheel
    ixx, iyy, izz, *products = wheel.inertia_kg_m2
    lopsided = dataclasses.replace(params, front_wheel=dataclasses.replace(
        wheel, inertia_kg_m2=(ixx * 1.01, iyy, izz, *products)))
    plant = MotorcyclePlant(lopsided, dataclasses.replace(options, backend="compiled"), tyres)
    assert not compiled_plant.axisymmetric_rotors(plant._compiled.params)
    assert plant._compiled.variant == "general"
    reference = MotorcyclePlant(lopsided, dataclasses.replace(options, backend="pinocchio"), tyres)
    q, v, z = _perturbed(reference, "disc")
    q[plant.mm.iq["front_wheel"]] = 0.7          # the spin angle matters for this wheel
    for p in (plant, reference):
        p.set_state(q, v, z)
        for _ in range(200):
            p.step(0.001, TORQUES)
    for x_c, x_r in zip(plant.get_state(), reference.get_state()):
        assert np.max(np.abs(x_c - x_r) / np.maximum(1.0, np.abs(x_r))) <= 1e-10


@pytest.mark.parametrize("method", INTEGRATORS)
def test_a_carried_first_stage_is_the_evaluated_one(method, tmp_path):
    """Steps after a loop readout take its forces as their first stage's: bit for bit a fresh evaluation's."""
    compiled, _ = _pair("disc", tmp_path)
    dyn = compiled._compiled
    state = _perturbed(compiled, "disc")
    finals = []
    for carried in (True, False):
        dyn.set_state(*state)
        dyn.set_torques(30.0, -2.0, 5.0)
        if carried:
            dyn.loop_block()
            dyn.set_torques(12.0, 1.5, 30.0)      # the carry does not depend on the torques
        else:
            dyn.set_torques(12.0, 1.5, 30.0)
        assert dyn.carried == carried
        dyn.step(method, 0.001, 3)
        finals.append(dyn.states[dyn.current].copy())
    assert np.array_equal(*finals)
    assert np.array_equal(dyn.loop_block().copy(), dyn.evaluate_readout()[compiled_plant.READOUT["loop"][0]:])


@pytest.mark.parametrize("method", INTEGRATORS)
def test_every_integrator_matches_pinocchio(method, tmp_path):
    compiled, reference = _pair("disc", tmp_path)
    state = _perturbed(reference, "disc")
    for plant in (compiled, reference):
        plant.options = dataclasses.replace(plant.options, integrator=method)
        plant.set_state(*state)
        for _ in range(1000):
            plant.step(0.001, TORQUES)
    for x_c, x_r in zip(compiled.get_state(), reference.get_state()):
        assert np.max(np.abs(x_c - x_r) / np.maximum(1.0, np.abs(x_r))) <= 1e-10


def test_readouts_match_pinocchio(tmp_path):
    compiled, reference = _pair("relaxation", tmp_path)
    for plant in (compiled, reference):
        plant.set_state(*_perturbed(reference, "relaxation"))
        plant.step(0.001, TORQUES)
    s_c, s_r = compiled.sensors(), reference.sensors()
    g_c, g_r = compiled.ground_truth(), reference.ground_truth()
    for field in dataclasses.fields(s_c):
        value = getattr(s_c, field.name)
        if isinstance(value, tuple) and value and isinstance(value[0], float):
            assert _relative(value, getattr(s_r, field.name)) <= 1e-12, field.name
    for field in dataclasses.fields(g_c):
        value, ref = getattr(g_c, field.name), getattr(g_r, field.name)
        if isinstance(value, float):
            assert abs(value - ref) <= 1e-12 * max(1.0, abs(ref)), field.name
        elif dataclasses.is_dataclass(value):
            for tf in dataclasses.fields(value):
                a, b = getattr(value, tf.name), getattr(ref, tf.name)
                assert np.allclose(a, b, rtol=1e-12, atol=1e-12), (field.name, tf.name)
    assert abs(compiled.energies_j()[0] - reference.energies_j()[0]) <= 1e-12 * reference.energies_j()[0]
    assert _relative(compiled.loop_readout(), loop_sample(reference)) <= 1e-12
    assert reference.loop_readout() is None


# Without tyres the "manoeuvre" is a free fall whose controller spins the wheel up without bound:
# it amplifies rounding (8825 against 8902 rad/s after 5 s), so it is checked by the step tests only.
@pytest.mark.parametrize("name", [o for o in OPTIONS if o not in ("no_tyres", "asymmetric")])
def test_manoeuvre_metrics_match_pinocchio(name, tmp_path):
    compiled, reference = _pair(name, tmp_path)
    runs = [metrics.manoeuvre_metrics(run_closed_loop(
        plant, RollController.from_config(STUDY.controller_config), load_scenario(STUDY.scenario),
        MANOEUVRE_S, STUDY.physics_dt_s, STUDY.control_dt_s), "moving_ref_throw")
        for plant in (compiled, reference)]
    for key, value in runs[1].items():
        if isinstance(value, float):
            assert abs(runs[0][key] - value) <= 1e-9 * max(abs(value), 1e-6), key


def test_stale_or_missing_library_falls_back_to_pinocchio(tmp_path, monkeypatch, capsys):
    from rw_sim_node import motorcycle
    monkeypatch.setenv(compiled_plant.LIBRARY_ENV, str(tmp_path / "absent.so"))
    monkeypatch.setattr(motorcycle, "_WARNED", [])
    params, options, tyres = _case("disc", tmp_path)
    plant = MotorcyclePlant(params, options, tyres)
    assert plant.backend == "pinocchio" and plant.loop_readout() is None
    assert "absent.so does not exist" in capsys.readouterr().err
