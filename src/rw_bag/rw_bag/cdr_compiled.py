"""CDR decoders compiled from a bag's own schema, for fast analysis (no ROS).

mcap_ros2 interprets the parsed schema field by field for every message, which dominates
the time of ``rw_bag analyze``. Here the same parsed schema (mcap_ros2's own parser,
``_for_each_msgdef``, so the schema semantics are mcap_ros2's) is handed to the code
generator the nodes use too (rw_common.cdr), which turns it once into one Python function
per type. Messages come back as ``types.SimpleNamespace`` with the fields mcap_ros2 gives
(uint8/byte arrays as bytes, other arrays as lists). Little-endian payloads only; anything
else (big-endian, wstring) is left to mcap_ros2 by :func:`compile_decoder` returning None.
tests/test_bag_analysis.py checks every contract type against mcap_ros2.
"""

from __future__ import annotations

from mcap_ros2._dynamic import TimeDefinition, _for_each_msgdef

from rw_common.cdr import build_decoder, build_encoder, build_layout


def compile_decoder(schema_name: str, schema_text: str):
    """A function ``bytes -> SimpleNamespace`` for ``schema_name``, or None if unsupported."""
    return build_decoder(_definitions(schema_name, schema_text), schema_name)


def compile_layout(schema_name: str, schema_text: str):
    """A function ``bytes -> {path: (offset, struct code, count)}`` (rw_common.cdr.build_layout), or None."""
    return build_layout(_definitions(schema_name, schema_text), schema_name)


def compile_encoder(schema_name: str, schema_text: str):
    """A function ``message -> bytes`` (little-endian CDR) for ``schema_name``, or None if unsupported.

    For writing a type whose message package is not installed (rw_bag.viewer_topics' TFMessage).
    """
    return build_encoder(_definitions(schema_name, schema_text), schema_name)


def _definitions(schema_name: str, schema_text: str) -> dict:
    """Every type of a schema, parsed by mcap_ros2, by full (pkg/msg/Type) and short (pkg/Type) name."""
    msgdefs = {"builtin_interfaces/Time": TimeDefinition, "builtin_interfaces/Duration": TimeDefinition}

    def collect(full_name, short_name, spec):
        msgdefs[full_name] = spec
        msgdefs[short_name] = spec

    _for_each_msgdef(schema_name, schema_text, collect)
    return msgdefs
