"""A private rclpy Context with one node and a single-threaded executor (used by record and play).

``with Session("recorder") as s: s.node ... s.executor.spin_once(0.1)``.  When a ``context`` is
given (a test's), it is used as it is and not shut down; otherwise a fresh Context is initialised
without rclpy's signal handlers (the caller decides what SIGINT/SIGTERM do) and shut down at exit.
"""

from __future__ import annotations

import contextlib
from types import TracebackType

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

__all__ = ["Session"]


class Session:
    """One node named ``name`` in a Context of its own (or the given one)."""

    def __init__(
        self, name: str, context: Context | None = None, *, ros_args: list[str] | None = None
    ) -> None:
        self.name = name
        self._own = context is None
        self.context = Context() if context is None else context
        self._ros_args = ros_args
        self.node: Node
        self.executor: SingleThreadedExecutor

    def __enter__(self) -> Session:
        if self._own:
            args = ["--ros-args", *self._ros_args] if self._ros_args else None
            rclpy.init(args=args, context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(self.name, context=self.context, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        with contextlib.suppress(Exception):
            self.executor.shutdown()
        with contextlib.suppress(Exception):
            self.node.destroy_node()  # type: ignore[no-untyped-call]
        if self._own:
            with contextlib.suppress(Exception):
                self.context.try_shutdown()
