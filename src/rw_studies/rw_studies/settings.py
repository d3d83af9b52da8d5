"""Run settings of the in-process studies, read from package://rw_studies/config/studies.yaml."""

from __future__ import annotations

from dataclasses import dataclass

from rw_common.config import ConfigError, Section, load_yaml, read_mapping
from rw_controller_node.compiled_controller import BACKENDS

DEFAULT_PATH = "package://rw_studies/config/studies.yaml"


@dataclass(frozen=True)
class StudySettings:
    """Which plant, controller and scenario files a study runs, for how long and at which steps (s)."""

    plant_config: str
    controller_config: str
    scenario: str
    duration_s: float
    physics_dt_s: float
    control_dt_s: float
    vehicle_config: str = ""        # motorcycle studies: vehicle file replacing the plant file's own
    controller_backend: str = "compiled"   # rw_controller_node.compiled_controller.BACKENDS

    @staticmethod
    def load(name: str, path: str = DEFAULT_PATH) -> StudySettings:
        """The validated settings of study ``name`` (ConfigError naming the studies if there is none)."""
        root = load_yaml(path)
        if name not in study_names(path):
            raise ConfigError(f"{path}: no study {name!r}; studies: {', '.join(study_names(path))}")
        sec = root.section(name)
        out = StudySettings(plant_config=sec.text("plant_config"),
                            controller_config=sec.text("controller_config"),
                            scenario=sec.text("scenario"),
                            duration_s=sec.number("duration_s", 0.0, 3600.0, open_lo=True),
                            physics_dt_s=sec.number("physics_dt_s", 0.0, 0.1, open_lo=True),
                            control_dt_s=sec.number("control_dt_s", 0.0, 0.1, open_lo=True),
                            vehicle_config=sec.text("vehicle_config", default=""),
                            controller_backend=sec.choice("controller_backend", BACKENDS))
        sec.finish()
        return out


def study_names(path: str = DEFAULT_PATH) -> list[str]:
    """The studies of ``path``: its entries with a plant_config (the others are pole sets and knobs)."""
    return [k for k, v in read_mapping(path).items() if isinstance(v, dict) and "plant_config" in v]


def retuned_poles(path: str = DEFAULT_PATH) -> tuple[complex, ...]:
    """The retuned pole set of rw_studies/config/studies.yaml (1/s), run beside the paper's poles."""
    return pole_set("retuned_poles", path)


def pole_set(name: str, path: str = DEFAULT_PATH) -> tuple[complex, ...]:
    """Pole set ``name`` of rw_studies/config/studies.yaml: three poles (1/s) of the sigma chain (12)."""
    sec = load_yaml(path).section(name)
    poles = _poles(sec)
    sec.finish()
    return poles


def _poles(sec: Section) -> tuple[complex, ...]:
    return tuple(complex(r, i) for r, i in zip(sec.vector("poles_real", 3, -1.0e3, 0.0),
                                               sec.vector("poles_imag", 3, -1.0e3, 1.0e3)))
