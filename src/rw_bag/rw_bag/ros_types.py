"""rclpy-side helpers shared by the recorder and the player: types and QoS (imports rclpy).

QoS in bags is stored as rosbag2 metadata v9 profiles (string enums, durations as
sec/nsec, see rw_bag.writer.qos_profile); these functions convert between those and
rclpy's QoSProfile, and adapt a subscription to what the publishers offer, as rosbag2's
recorder does: reliable only if every publisher is reliable, transient-local only if
every publisher is.
"""

from __future__ import annotations

import importlib

import yaml
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from rw_bag import msgdefs
from rw_bag.writer import qos_profile

NS_PER_S = 1_000_000_000


def import_message_type(type_name: str):
    """The generated Python class of ``pkg/msg/Type`` (needs the interface package built)."""
    package, name = msgdefs.split_type(type_name)
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as exc:
        raise LookupError(f"message type {type_name} is not importable ({exc}); "
                          f"build and source its package") from None


def _duration(d: Duration) -> dict:
    ns = d.nanoseconds
    return {"sec": ns // NS_PER_S, "nsec": ns % NS_PER_S}


def offered_profile(qos: QoSProfile) -> dict:
    """A publisher's discovered QoS as a v9 profile (history/depth as discovery reports them)."""
    return qos_profile(reliability=qos.reliability.name.lower(), durability=qos.durability.name.lower(),
                       history=qos.history.name.lower(), depth=qos.depth,
                       liveliness=qos.liveliness.name.lower(), deadline=_duration(qos.deadline),
                       lifespan=_duration(qos.lifespan),
                       liveliness_lease_duration=_duration(qos.liveliness_lease_duration))


def playback_qos(offered_yaml: str, depth: int) -> QoSProfile:
    """Publisher QoS for replay from a channel's ``offered_qos_profiles`` (v9 or v8 YAML).

    Reliable unless every recorded publisher was best-effort; transient-local if any was.
    Without profiles: reliable, volatile.
    """
    profiles = yaml.safe_load(offered_yaml) if offered_yaml else []
    profiles = profiles if isinstance(profiles, list) else []
    reliability = [str(p.get("reliability", "")).lower() for p in profiles]
    durability = [str(p.get("durability", "")).lower() for p in profiles]
    # v8 stores integer enums: reliability 1 reliable / 2 best_effort; durability 1 transient_local.
    best_effort = bool(reliability) and all(r in ("best_effort", "2") for r in reliability)
    latched = any(d in ("transient_local", "1") for d in durability)
    reliability = ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
                      liveliness=LivelinessPolicy.AUTOMATIC)
