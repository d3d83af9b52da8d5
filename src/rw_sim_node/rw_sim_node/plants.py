"""The plants a simulator or an emulated HIL device can run, by name (no rclpy).

``make_plant(kind, path)`` imports the plant's module on demand and builds it with
``<Class>.from_config(path)`` (an empty path: the module's DEFAULT_PATH, the plant's own
installed file), so a plant still under construction does not break the others.
"""

from __future__ import annotations

import importlib

from rw_common.config import ConfigError

PLANTS = {"pendulum": ("rw_sim_node.pendulum", "PendulumPlant"),
          "motorcycle": ("rw_sim_node.motorcycle", "MotorcyclePlant")}


def make_plant(kind: str, config_path: str):
    """The plant ``kind`` (a key of PLANTS) from its YAML file ('': its own); ConfigError if unavailable."""
    if kind not in PLANTS:
        raise ConfigError(f"plant {kind!r} is not one of {sorted(PLANTS)}")
    module, cls = PLANTS[kind]
    try:
        loaded = importlib.import_module(module)
        plant_class = getattr(loaded, cls)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"plant {kind!r} is not available ({module}.{cls}: {exc})") from None
    return plant_class.from_config(config_path or loaded.DEFAULT_PATH)
