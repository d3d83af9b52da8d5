"""rw_common.config: validated parameters and the extends mechanism every file shares."""

import subprocess
import sys

import pytest

from rw_common.config import ConfigError, load_yaml


def write(path, text):
    path.write_text(text)
    return path


def test_refusals_name_file_key_value_and_range(tmp_path):
    cfg = load_yaml(write(tmp_path / "a.yaml", "gain: -2\nmode: fast\nlist: [1, 2]\n"))
    with pytest.raises(ConfigError, match=r"a.yaml: gain = -2.0 is outside the allowed range \[0, 10\]"):
        cfg.number("gain", 0.0, 10.0)
    with pytest.raises(ConfigError, match=r"mode = 'fast' is not one of \['slow'\]"):
        cfg.choice("mode", ["slow"])
    with pytest.raises(ConfigError, match="must be a list of 3 numbers"):
        cfg.vector("list", 3)
    with pytest.raises(ConfigError, match="missing"):
        cfg.number("absent")


def test_unknown_keys_are_refused(tmp_path):
    cfg = load_yaml(write(tmp_path / "a.yaml", "gain: 1\ngian: 2\n"))
    cfg.number("gain")
    with pytest.raises(ConfigError, match="unknown key.*gian"):
        cfg.finish()


def test_extends_merges_nested_keys_and_names_the_chain(tmp_path):
    write(tmp_path / "base.yaml", "law:\n  poles: [-6, -6]\n  tau_s: 1.0\nname: base\n")
    variant = write(tmp_path / "variant.yaml", "extends: base.yaml\nlaw:\n  tau_s: 0.1\n")
    cfg = load_yaml(variant)
    law = cfg.section("law")
    assert law.number("tau_s") == 0.1 and law.vector("poles", 2) == (-6.0, -6.0)
    assert cfg.text("name") == "base"
    with pytest.raises(ConfigError, match="variant.yaml extending .*base.yaml: law.tau_s"):
        law.number("tau_s", 0.5, 2.0)


def test_extends_cycles_and_missing_bases_are_refused(tmp_path):
    write(tmp_path / "a.yaml", "extends: b.yaml\n")
    write(tmp_path / "b.yaml", "extends: a.yaml\n")
    with pytest.raises(ConfigError, match="cycle"):
        load_yaml(tmp_path / "a.yaml")
    write(tmp_path / "c.yaml", "extends: nowhere.yaml\n")
    with pytest.raises(ConfigError, match="nowhere.yaml: file not found.*extended by"):
        load_yaml(tmp_path / "c.yaml")


def test_exponent_floats_without_a_dot_are_numbers(tmp_path):
    # PyYAML (YAML 1.1) reads 1e-06 as a string; what Python prints must load as written.
    text = "a: 1e-06\nb: -2.5E+3\nc: 3e2\nd: 1.0e-3\nword: e5\nv: [1e-6, 2]\n"
    cfg = load_yaml(write(tmp_path / "a.yaml", text))
    assert cfg.number("a") == 1e-06 and cfg.number("b") == -2500.0 and cfg.number("c") == 300.0
    assert cfg.number("d") == 1e-3 and cfg.vector("v", 2) == (1e-6, 2.0)
    assert cfg.text("word") == "e5"
    with pytest.raises(ConfigError, match="must be a number"):
        cfg.number("word")


@pytest.mark.parametrize("command", [["rw_studies.paper", "--study", "pendulum"],
                                     ["rw_studies.delay_study", "--inprocess"]])
def test_an_output_folder_that_cannot_be_written_is_refused_before_the_run(tmp_path, command):
    """--out is checked first: a long run's results are not lost at its end for want of a folder."""
    (tmp_path / "a_file").write_text("")
    proc = subprocess.run([sys.executable, "-m", *command, "--out", str(tmp_path / "a_file")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert f"--out = '{tmp_path / 'a_file'}' is not a directory this process can write" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
