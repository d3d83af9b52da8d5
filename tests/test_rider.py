"""Rider scenarios (rw_rider_node.scenarios) against the paper and independent geometry."""

import math

import numpy as np
import pytest
import yaml

from rw_common.config import ConfigError, resolve_path
from rw_contract.signals import RiderDemand
from rw_rider_node.scenarios import DEFAULT_PATH, load_scenario, scenario_names

REQUIRED = {"paper_ramp_steer", "step_steer", "sine_sweep", "lane_change", "constant_radius",
            "pendulum_hold"}


def _file():
    return yaml.safe_load(resolve_path(DEFAULT_PATH).read_text())


def _vehicle_path():
    return resolve_path(_file()["kinematics"]["vehicle_path"]).resolve()


def _kinematics():
    """Wheelbase, caster and g of the scenarios' vehicle file, read here without the module."""
    data = yaml.safe_load(_vehicle_path().read_text())
    geom = data["geometry"]
    return {"wheelbase_m": geom["front_wheel_centre_m"][0] - geom["rear_wheel_centre_m"][0],
            "caster_rad": geom["caster_rad"], "gravity_m_s2": data["gravity_m_s2"]}


def _write(tmp_path, scenarios, vehicle_path=None):
    path = tmp_path / "scenarios.yaml"
    path.write_text(yaml.safe_dump({"kinematics": {"vehicle_path": str(vehicle_path or _vehicle_path())},
                                    "scenarios": scenarios}))
    return path


def _ground_heading_rad(steer_rad, caster_rad, roll_rad):
    """Heading of the front wheel's line on the road, by 3-D rotation (independent of the module).

    Steering axis in base_link tilted back by the caster; the wheel plane (normal +y) is
    rotated about it by the steer angle, then the vehicle rolls about x (REP-103, roll
    positive right side down). The wheel's line on the road is normal x z_up.
    """
    def rot(axis, angle):
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    steer_axis = [-math.sin(caster_rad), 0.0, math.cos(caster_rad)]
    normal = rot([1, 0, 0], roll_rad) @ rot(steer_axis, steer_rad) @ np.array([0.0, 1.0, 0.0])
    line = np.cross(normal, [0.0, 0.0, 1.0])
    return math.atan2(line[1], line[0])


def test_all_required_scenarios_exist_and_load():
    assert REQUIRED <= set(scenario_names())
    for name in scenario_names():
        sc = load_scenario(name)
        assert sc.duration_s > 0
        assert isinstance(sc.demand(0.5 * sc.duration_s), RiderDemand)
        assert sc.demand(0.0).scenario == name


def test_paper_ramp_steer_matches_section_3_3():
    sc = load_scenario("paper_ramp_steer")
    assert sc.speed_m_s == pytest.approx(20.0)
    assert sc.duration_s == pytest.approx(10.0)
    assert sc.demand(0.0).steer_angle_demand_rad == pytest.approx(0.0, abs=1e-12)
    assert sc.demand(2.0).steer_angle_demand_rad == pytest.approx(math.radians(0.4), rel=1e-6)
    for t in (4.0, 6.0, 10.0, 30.0):
        d = sc.demand(t)
        assert d.steer_angle_demand_rad == pytest.approx(math.radians(0.8), rel=1e-6)
        assert d.speed_demand_m_s == pytest.approx(20.0)
    assert sc.demand(3.0).steer_angle_demand_rad > 0.0   # left turn in REP-103


def test_pendulum_hold_is_still():
    sc = load_scenario("pendulum_hold")
    for t in np.linspace(0, sc.duration_s, 11):
        d = sc.demand(float(t))
        assert d.steer_angle_demand_rad == 0.0 and d.speed_demand_m_s == 0.0


def test_constant_radius_steer_gives_the_radius_by_3d_geometry():
    sc = load_scenario("constant_radius")
    kin = _kinematics()
    radius_m = _file()["scenarios"]["constant_radius"]["radius_m"]
    roll = -math.atan(sc.speed_m_s ** 2 / (kin["gravity_m_s2"] * radius_m))   # left lean
    steer = sc.demand(sc.duration_s).steer_angle_demand_rad
    heading = _ground_heading_rad(steer, kin["caster_rad"], roll)
    # bicycle kinematics on the road: curvature = tan(ground steer) / wheelbase
    assert kin["wheelbase_m"] / math.tan(heading) == pytest.approx(radius_m, rel=0.01)


def test_constant_radius_upright_zero_caster_is_the_bicycle_model(tmp_path):
    kin = dict(_kinematics(), caster_rad=0.0)
    upright_axis = tmp_path / "vehicle.yaml"          # the scenarios' vehicle with a vertical steering axis
    upright_axis.write_text(f"extends: {_vehicle_path()}\ngeometry:\n  caster_rad: 0.0\n")
    path = _write(tmp_path, {"slow": {"kind": "constant_radius", "speed_m_s": 0.0,
                                      "duration_s": 3.0, "start_s": 0.0, "ramp_s": 1.0,
                                      "radius_m": 10.0}}, upright_axis)
    sc = load_scenario("slow", path)
    assert sc.demand(2.0).steer_angle_demand_rad == pytest.approx(
        math.atan(kin["wheelbase_m"] / 10.0), rel=1e-9)
    assert sc.demand(0.5).steer_angle_demand_rad == pytest.approx(
        0.5 * math.atan(kin["wheelbase_m"] / 10.0), rel=1e-9)


def test_lane_change_reaches_the_offset_with_straight_heading():
    sc = load_scenario("lane_change")
    spec = _file()["scenarios"]["lane_change"]
    kin = _kinematics()
    dt = 1e-3
    x = y = psi = 0.0
    u = sc.speed_m_s
    for t in np.arange(0.0, sc.start_s + spec["manoeuvre_s"], dt):
        ground = _ground_heading_rad(sc.demand(float(t)).steer_angle_demand_rad,
                                     kin["caster_rad"], 0.0)
        psi += u * math.tan(ground) / kin["wheelbase_m"] * dt
        x += u * math.cos(psi) * dt
        y += u * math.sin(psi) * dt
    assert y == pytest.approx(spec["offset_m"], rel=0.03)
    assert abs(psi) < 1e-3
    assert sc.demand(sc.duration_s).steer_angle_demand_rad == 0.0


def test_sine_sweep_half_waves_count_the_chirp():
    sc = load_scenario("sine_sweep")
    spec = _file()["scenarios"]["sine_sweep"]
    t = np.arange(sc.start_s + 1e-4, sc.start_s + spec["sweep_s"], 1e-3)
    steer = np.array([sc.demand(float(ti)).steer_angle_demand_rad for ti in t])
    crossings = np.count_nonzero(np.diff(np.sign(steer)) != 0)
    # phase advance of a linear chirp: 2 pi (f0 + f1) / 2 T -> (f0 + f1) T half-waves
    expected = (spec["f0_hz"] + spec["f1_hz"]) * spec["sweep_s"]
    assert abs(crossings - expected) <= 1
    assert steer[0] > 0.0                   # first half-wave to the left
    assert np.max(np.abs(steer)) == pytest.approx(spec["steer_rad"], rel=0.01)


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError) as err:
        load_scenario("no_such_scenario")
    for name in REQUIRED:
        assert name in str(err.value)


@pytest.mark.parametrize("entry, words", [
    ({"kind": "ramp", "speed_m_s": 20.0, "duration_s": 5.0, "start_s": 0.0, "ramp_s": 1.0,
      "steer_rad": 3.0}, ["steer_rad", "3.0", "range"]),
    ({"kind": "ramp", "speed_m_s": 20.0, "duration_s": 5.0, "start_s": 0.0, "ramp_s": 1.0,
      "steer_rad": 0.01, "stear_rad": 0.02}, ["unknown", "stear_rad"]),
    ({"kind": "wobble", "speed_m_s": 20.0, "duration_s": 5.0, "start_s": 0.0},
     ["kind", "wobble"]),
    ({"kind": "lane_change", "speed_m_s": 0.0, "duration_s": 5.0, "start_s": 0.0,
      "manoeuvre_s": 2.0, "offset_m": 3.0}, ["speed_m_s", "0.0"]),
    ({"kind": "hold", "speed_m_s": 1.0, "duration_s": 5.0, "start_s": 9.0},
     ["start_s", "9.0"]),
])
def test_bad_scenario_values_are_refused(tmp_path, entry, words):
    path = _write(tmp_path, {"bad": entry})
    with pytest.raises(ConfigError) as err:
        load_scenario("bad", path)
    for word in words:
        assert word in str(err.value)
    assert str(path) in str(err.value)


def test_schedule_publishes_on_the_grid_lead_ahead_and_covers_t0_first():
    from rw_rider_node.schedule import RiderSchedule

    ms = 1_000_000
    s = RiderSchedule(rate_hz=500.0, lead_s=0.002, clock_window=50, resync_after=3)
    assert s.on_plant_clock(0) == [(0, 0), (2 * ms, 2 * ms)]        # t itself, then t + lead
    assert s.on_plant_clock(1 * ms) == []                            # between grid points
    assert s.on_plant_clock(2 * ms) == [(4 * ms, 4 * ms)]
    assert s.on_plant_clock(7 * ms) == [(9 * ms, 9 * ms)]            # a skipped grid point: the reading's
    assert s.on_plant_clock(8 * ms) == [(10 * ms, 10 * ms)]


def test_schedule_refuses_a_clock_reading_off_its_window_and_follows_a_restarted_plant():
    from rw_rider_node.schedule import RiderSchedule

    ms, said = 1_000_000, []
    s = RiderSchedule(rate_hz=500.0, lead_s=0.0, clock_window=50, resync_after=3, say=said.append)
    assert s.on_plant_clock(0) == [(0, 0)] and s.on_plant_clock(2 * ms) == [(2 * ms, 2 * ms)]
    assert s.on_plant_clock(100_000 * 10**9) == []                   # forged, far ahead: refused, said
    assert s.on_plant_clock(4 * ms) == [(4 * ms, 4 * ms)]            # the real clock goes on
    assert s.refused_readings == 1 and "refused: ahead" in said[-1]
    assert s.on_plant_clock(0) == [] and s.on_plant_clock(2 * ms) == []    # a restarted plant: from 0 again
    assert s.on_plant_clock(4 * ms) == [(4 * ms, 4 * ms)]            # three in a row: resynchronised
    assert "resynchronised" in said[-1] and s.refused_readings == 3
    assert s.on_plant_clock(6 * ms) == [(6 * ms, 6 * ms)]


def test_a_restarted_schedule_takes_a_new_plants_clock_at_once_and_covers_its_first_reading():
    from rw_rider_node.schedule import RiderSchedule

    ms = 1_000_000
    s = RiderSchedule(rate_hz=500.0, lead_s=0.002, clock_window=50, resync_after=3)
    s.on_plant_clock(2000 * ms)
    s.restart()                                                    # a hand-over of /clock (rider_node)
    assert s.on_plant_clock(2 * ms) == [(2 * ms, 2 * ms), (4 * ms, 4 * ms)]   # no resync wait; t covered
    assert s.on_plant_clock(4 * ms) == [(6 * ms, 6 * ms)] and s.refused_readings == 0


def test_schedule_without_lead_and_on_a_wall_timer():
    from rw_rider_node.schedule import RiderSchedule

    s = RiderSchedule(rate_hz=100.0, lead_s=0.0, clock_window=50, resync_after=3)
    assert s.on_timer(5_000_000_000) == [(0, 5_000_000_000)]       # scenario time from the first tick
    assert s.on_timer(5_010_000_000) == [(10_000_000, 5_010_000_000)]
