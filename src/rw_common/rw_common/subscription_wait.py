"""A wait set on a node's hot-path subscriptions: the per-cycle stand-in for ``spin_once``.

rclpy's SingleThreadedExecutor rebuilds, on every ``spin_once``, a wait set of every entity
of the node (subscriptions, timers, the parameter services, QoS event handlers), about
0.3 ms of Python per call on this VM (cProfile of the lock-step graph, docs/interfaces.md).
SubscriptionWait builds one of the given subscriptions and a stop guard condition (triggered
on SIGINT/SIGTERM by rw_common.stop_signals) once,
waits on it, and runs each subscription's own callback for every message it takes, so the
node code is the same whichever path delivers the message (a callback that takes two
arguments gets the message info too, as from the executor; a subscription given as
``sourced`` is taken through rw_common.message_source, and its callback gets a
``Taken``: the bytes with the publisher's GID). The executor still serves the
node's other entities whenever the node lets it spin (at start, when a wait times out);
subscriptions created in the :class:`WaitSetOnly` group are left to the wait set alone.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.executors import ExternalShutdownException, TimeoutException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.guard_condition import GuardCondition
from rclpy.subscription import Subscription

from rw_common import stop_signals
from rw_common.message_source import SourceTake

NS_PER_S = 1_000_000_000
SERVICE_PERIOD_S = 0.1
"""Longest wall time, s, between two services of a node's timers and services while its inputs
flow, so that ``ros2 param dump`` or ``ros2 node info`` answers a busy lock-step node: one
:func:`serve_ready` costs about 0.3 ms (the executor's wait-set rebuild), 0.3 % at this period."""


class WaitSetOnly(CallbackGroup):
    """Callback group of subscriptions that only a SubscriptionWait serves: the executor skips them.

    rclpy's executors leave out of their wait set every entity whose group cannot execute,
    so a ``spin_once`` that serves a node's timers and services neither rebuilds its wait
    set with these subscriptions nor takes their messages. Their QoS event handlers (an
    incompatible publisher, say), which rclpy puts in the subscription's group, are left to
    the executor: the wait set does not serve them.
    """

    def can_execute(self, entity: Any) -> bool:
        """The subscriptions never by the executor; their event handlers by it."""
        return not isinstance(entity, Subscription)

    def beginning_execution(self, entity: Any) -> bool:
        """As can_execute (event handlers run concurrently with nothing of this group)."""
        return not isinstance(entity, Subscription)

    def ending_execution(self, entity: Any) -> None:
        """Nothing to release."""


class SubscriptionWait:
    """Waits on ``subscriptions`` of ``node`` alone; ExternalShutdownException after SIGINT."""

    def __init__(self, node: Any, subscriptions: list[Any], sourced: tuple[Any, ...] = ()) -> None:
        """Wait on ``subscriptions``; those also in ``sourced`` are taken with their publisher's GID."""
        self.context = node.context
        self.subs: list[Any] = []
        self.with_info: list[bool] = []
        self.takers: dict[int, SourceTake] = {}
        self.stop = GuardCondition(None, None, self.context)      # triggered on SIGINT/SIGTERM
        stop_signals.register(self.stop.trigger)
        self.add(*subscriptions, sourced=sourced)

    def add(self, *subs: Any, sourced: tuple[Any, ...] = ()) -> None:
        """Wait on ``subs`` too from the next wait on (a new wait set: for rare additions)."""
        for sub in subs:
            self.subs.append(sub)
            self.with_info.append(sub._callback_type is Subscription.CallbackType.WithMessageInfo)
            if any(sub is s for s in sourced):
                self.takers[id(sub)] = SourceTake(sub)
        self.wait_set = _rclpy.WaitSet(len(self.subs), 1, 0, 0, 0, 0, self.context.handle)

    def wait(self, timeout_s: float) -> int:
        """Wait up to timeout_s (wall, s) for messages; run the callback of each. Returns their count."""
        ws = self.wait_set
        ws.clear_entities()
        for sub in self.subs:
            ws.add_subscription(sub.handle)
        ws.add_guard_condition(self.stop.handle)
        ws.wait(max(0, round(timeout_s * NS_PER_S)))
        if not self.context.ok():
            raise ExternalShutdownException()
        count = 0
        for sub, with_info in zip(self.subs, self.with_info):
            handle, msg_type, raw, callback = sub.handle, sub.msg_type, sub.raw, sub.callback
            taker = self.takers.get(id(sub))
            if taker is not None:
                while (taken := taker.take()) is not None:
                    callback(taken)
                    count += 1
                continue
            while (msg_info := handle.take_message(msg_type, raw)) is not None:
                if with_info:
                    callback(*msg_info)
                else:
                    callback(msg_info[0])
                count += 1
        return count

    def destroy(self) -> None:
        """Unregister and destroy the stop guard condition; free the GID takers' buffers."""
        for taker in self.takers.values():
            taker.destroy()
        stop_signals.unregister(self.stop.trigger)
        self.stop.destroy()


def serve_ready(executor: Any) -> int:
    """Run every callback ``executor`` finds ready in one wait without timeout; their count.

    ``spin_once`` runs one callback per call, so with several due (a timer and a parameter
    service, say) the others would wait for the next call; this takes them all. The
    executor, with a zero timeout, yields what one wait found, then raises TimeoutException.
    """
    ran = 0
    while True:
        try:
            handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=0.0)
        except TimeoutException:
            return ran
        handler()
        handler.result()            # re-raises what the callback raised
        ran += 1


class ServicePacer:
    """Serves an executor's ready callbacks (:func:`serve_ready`) at most every ``period_s`` of wall time."""

    def __init__(self, executor: Any, period_s: float = SERVICE_PERIOD_S) -> None:
        self.executor, self.period_s = executor, period_s
        self.next_s = time.monotonic() + period_s

    def __call__(self) -> int:
        """Serve when due; the number of callbacks run."""
        now = time.monotonic()
        if now < self.next_s:
            return 0
        self.next_s = now + self.period_s
        return serve_ready(self.executor)


def spin_on_inputs(node: Any, executor: Any, period_s: float,
                   after_wait: Callable[[], None] | None = None, drain: bool = False,
                   after_take: Callable[[], None] | None = None,
                   due_in: Callable[[], float] | None = None) -> None:
    """Serve ``node.inputs`` through one :class:`SubscriptionWait` until SIGINT or shutdown.

    Those of them also in ``node.sourced_inputs`` (if the node has it) are taken with their
    publisher's GID.

    Waits last at most ``period_s`` (s) and :data:`SERVICE_PERIOD_S`; the rest of the node
    (timers, services) is served every SERVICE_PERIOD_S whether inputs flow or not
    (:class:`ServicePacer`); with ``due_in`` (steady s until the node's next timed work, which
    ``after_wait`` does), no longer than that either. ``after_take`` runs after every wait that
    took messages (their callbacks have run), before that service; ``after_wait`` after every
    wait. The stop (KeyboardInterrupt, ExternalShutdownException, or a RuntimeError of a stop
    inside an rclpy call) propagates to rw_common.node_support.run_node, which ends the node.
    With ``drain``, a stop signal first runs the callbacks of the messages that had already
    arrived (as the recorder takes what it was sent), so a node stopped right after its last
    input still answers it.
    """
    inputs = SubscriptionWait(node, node.inputs, sourced=getattr(node, "sourced_inputs", ()))
    serve = ServicePacer(executor)
    timeout_s = min(period_s, SERVICE_PERIOD_S)
    try:
        while node.context.ok():
            wait_s = timeout_s if due_in is None else min(timeout_s, due_in())
            if inputs.wait(wait_s) and after_take is not None:
                after_take()
            serve()
            if after_wait is not None:
                after_wait()
    except KeyboardInterrupt:
        if drain and node.context.ok():
            inputs.wait(0.0)
        raise
    finally:
        inputs.destroy()
