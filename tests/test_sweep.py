"""Parameter sweeps (rw_studies.sweep): the same rows on local processes and on a Dask cluster,
resumable tables, one-line refusals of bad sweep files."""

import csv
import pathlib
import subprocess
import sys

import pytest

from rw_studies.sweep import Sweep, read_rows, run_sweep

SWEEP = """study: manoeuvre
modes: [moving_ref, moving_ref_throw]
sampling: grid
points: 2
capsize_roll_rad: 1.0
duration_s: 2.0
output_dir: {out}
parameters:
  "scenario:ramp_s": {{scale: [0.5, 1.0]}}
  "vehicle:com_height_m": {{offset: [-0.03, 0.03]}}
"""


def _sweep(tmp_path: pathlib.Path, text: str = SWEEP) -> Sweep:
    path = tmp_path / "small_sweep.yaml"
    path.write_text(text.format(out=tmp_path / "out"))
    return Sweep.load(path)


def test_local_processes_and_a_dask_cluster_give_identical_rows(tmp_path):
    from distributed import LocalCluster

    sweep = _sweep(tmp_path)
    assert len(sweep.runs()) == 8                        # 2 x 2 grid points x 2 modes
    local = run_sweep(sweep, tmp_path / "local", workers=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dask = run_sweep(sweep, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert local == dask
    assert [int(r["run"]) for r in local] == list(range(8))
    assert all(r["stable"] == "True" and r["error"] == "" for r in local)
    ramps = {float(r["scenario:ramp_s (scale)"]) for r in local}
    assert ramps == {0.5, 1.0}
    powers = {r["peak_power_W"] for r in local}
    assert len(powers) == 8                              # every perturbation changed the run


def test_an_interrupted_sweep_resumes_without_rerunning(tmp_path):
    sweep = _sweep(tmp_path)
    out = tmp_path / "resume"
    first = run_sweep(sweep, out, workers=1, limit=3, progress=False)
    assert len(first) == 3
    table = out / "runs.csv"
    rows = read_rows(table)
    rows[0]["error"] = "kept from the first pass"
    with table.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    full = run_sweep(sweep, out, workers=2, progress=False)
    assert len(full) == 8 and full[0]["error"] == "kept from the first pass"
    again = run_sweep(sweep, out, workers=2, restart=True, progress=False)
    assert again[0]["error"] == ""
    kept = [read_rows(p) for p in out.glob("runs.*.csv")]      # --restart renames, never deletes
    assert len(kept) == 1 and kept[0][0]["error"] == "kept from the first pass"


def _mark_first_row(table: pathlib.Path, text: str) -> None:
    rows = read_rows(table)
    rows[0]["error"] = text
    with table.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def test_a_comment_edit_resumes_and_a_changed_definition_keeps_the_old_table(tmp_path):
    """The table belongs to the sweep's definition, not to its text; nothing is ever deleted."""
    out = tmp_path / "edits"
    run_sweep(_sweep(tmp_path), out, workers=1, limit=1, progress=False)
    _mark_first_row(out / "runs.csv", "the first run")
    commented = "# a note about this sweep\n" + SWEEP.replace("output_dir:", "output_dir:  ")
    rows = run_sweep(_sweep(tmp_path, commented), out, workers=1, limit=1, progress=False)
    assert rows[0]["error"] == "the first run"                  # resumed, not run again
    changed = SWEEP.replace("offset: [-0.03, 0.03]", "offset: [-0.02, 0.02]")
    rows = run_sweep(_sweep(tmp_path, changed), out, workers=1, limit=1, progress=False)
    assert rows[0]["error"] == ""                                # a new table for the new definition
    kept = [read_rows(p) for p in out.glob("runs.*.csv")]
    assert len(kept) == 1 and kept[0][0]["error"] == "the first run"


def test_a_bad_scheduler_is_refused_before_the_table_is_touched(tmp_path):
    from rw_common.config import ConfigError

    out = tmp_path / "kept"
    run_sweep(_sweep(tmp_path), out, workers=1, limit=1, progress=False)
    before = (out / "runs.csv").read_text()
    with pytest.raises(ConfigError, match="--scheduler '10.0.0.5'"):
        run_sweep(_sweep(tmp_path), out, scheduler="10.0.0.5", restart=True, progress=False)
    assert (out / "runs.csv").read_text() == before and not list(out.glob("runs.*.csv"))


def test_monte_carlo_draws_are_seeded(tmp_path):
    text = SWEEP.replace("sampling: grid\npoints: 2", "sampling: monte_carlo\nsamples: 5\nseed: 3")
    a, b = _sweep(tmp_path, text), _sweep(tmp_path, text)
    assert a.samples() == b.samples() and len(a.runs()) == 10
    assert all(0.5 <= s[0] <= 1.0 and -0.03 <= s[1] <= 0.03 for s in a.samples())


@pytest.mark.parametrize("change, message", [
    (("scale: [0.5, 1.0]", "scale: [1.0, 0.5]"), "allowed: lo <= hi"),
    (('"scenario:ramp_s"', '"scenario:ramp_time"'), "no key 'ramp_time'"),
    (('"scenario:ramp_s"', '"wheel:ramp_s"'), "is not vehicle:<key>"),
    (("modes: [moving_ref, moving_ref_throw]", "modes: [fast]"), "not one of"),
    (("modes: [moving_ref, moving_ref_throw]", "modes: []"), "must be a non-empty list"),
    (('"scenario:ramp_s"', '"vehicle:bodies.main_body"'), "'bodies.main_body' is dict"),
    (('"scenario:ramp_s"', '"vehicle:bodies.main_body.com_m[5]"'), "indexes a list of 3"),
    (("study: manoeuvre", "study: manouver"), "no study 'manouver'; studies: pendulum, manoeuvre"),
])
def test_bad_sweep_files_are_refused_in_one_line(tmp_path, change, message):
    path = tmp_path / "bad.yaml"
    path.write_text(SWEEP.format(out=tmp_path / "out").replace(*change))
    proc = subprocess.run([sys.executable, "-m", "rw_studies.sweep", str(path), "--workers", "1"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
