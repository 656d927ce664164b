"""The ``main`` of a node process: the ``--ros-args`` checked, rclpy initialised, spun, shut down.

Shutdown is bounded and deaf to more signals: once the node stops spinning (the first SIGINT or
SIGTERM), further SIGINT/SIGTERM are ignored (rclpy's handlers, which would shut the context
down again under ``destroy_node``, are taken away), and a watchdog ends the process with
:data:`EXIT_SHUTDOWN_STUCK` if destroying the node and shutting rclpy down take longer than
:data:`SHUTDOWN_TIMEOUT_S`, after one ``error:`` line and flushing the output.

The watchdog is a Python thread, and a call into rclpy's C++ that blocks while holding the
interpreter lock keeps it from running. Two bounds need no interpreter: :mod:`faulthandler`
writes every thread's stack to stderr a second later, and a POSIX timer whose expiry runs the
C library's ``_exit`` on a thread of its own ends the process with the same status another
second later (:func:`_exit_later`; where no such timer can be armed, faulthandler ends the
process, with its fixed status 1).
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import os
import re
import signal
import sys
import threading
from collections.abc import Callable, Sequence

from rclpy.exceptions import ParameterException
from rclpy.node import Node

from thrust_estimator.config.parameters import node_parameters
from thrust_estimator.config.ros_args import check_ros_args, file_of
from thrust_estimator.core.errors import ParameterError, ThrustEstimatorError, in_file

__all__ = ["EXIT_SHUTDOWN_STUCK", "READY_TEXT", "SHUTDOWN_TIMEOUT_S", "run_node"]

SHUTDOWN_TIMEOUT_S = 5.0
"""Longest time [s] destroying the node and shutting rclpy down may take before the watchdog ends it."""
EXIT_SHUTDOWN_STUCK = 3
"""Exit status of a node process whose shutdown did not finish within :data:`SHUTDOWN_TIMEOUT_S`."""
READY_TEXT = "running (SIGINT or SIGTERM stops it)"
"""The INFO line a node logs once it is built and about to spin."""
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def run_node(
    factory: Callable[[], Node], args: Sequence[str] | None = None, *, node_name: str | None = None
) -> int:
    """Init rclpy, spin the node from ``factory`` until Ctrl-C or SIGTERM, shut down; return the exit status.

    With ``node_name`` (the node's own name, :func:`~thrust_estimator.config.parameters.node_parameters`)
    the ``--ros-args`` are checked first (:func:`~thrust_estimator.config.ros_args.check_ros_args`):
    a params file that is missing, not YAML or holds a key the node does not declare, and a
    ``-p`` of an unknown key, end the node with one ``error:`` line naming the file and key;
    a params file with no section for the node is one ``warning:`` line. A configuration
    error at start-up (a ParameterError, or rclpy refusing a value outside a declared range)
    is printed as one line (naming the params file that set the key) and gives exit status 2.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.impl.implementation_singleton import rclpy_implementation

    argv = list(args) if args is not None else list(sys.argv)
    if node_name is not None:
        try:
            declared = [p.name for p in node_parameters(node_name)]
            for warning in check_ros_args(argv, node_name, declared):
                print(warning, file=sys.stderr)
        except ThrustEstimatorError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    try:
        rclpy.init(args=argv)
    except rclpy_implementation.RCLError as exc:
        print(f"error: invalid --ros-args: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    node: Node | None = None
    try:
        node = factory()
        # the executor is built before the ready line: a signal right after that line must not land
        # inside its constructor (a half-built executor's __del__ prints a traceback at exit)
        executor = rclpy.get_global_executor()
        node.get_logger().info(READY_TEXT)
        rclpy.spin(node, executor)
    except (ThrustEstimatorError, ParameterException) as exc:
        path = _params_file_of(exc, argv, node_name)
        print(f"error: {in_file(path, str(exc)) if path else exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except rclpy_implementation.RCLError:
        # SIGINT/SIGTERM shut the context down between two waits of the executor: a clean stop
        if rclpy.ok():
            raise
    finally:
        _bounded_shutdown(node)
    return 0


def _bounded_shutdown(node: Node | None) -> None:
    """Destroy ``node`` and shut rclpy down with further SIGINT/SIGTERM ignored, under a watchdog."""
    import rclpy
    from rclpy.signals import uninstall_signal_handlers

    if threading.current_thread() is threading.main_thread():
        # ignored, not handled: SIG_IGN also holds through the interpreter's finalization, where
        # Python resets the signals it handles to their default (SIGTERM: terminate)
        for sig in _STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
        uninstall_signal_handlers()  # rclpy's: they would shut the context down again
        for sig in _STOP_SIGNALS:  # the uninstall restored what was there before rclpy.init
            signal.signal(sig, signal.SIG_IGN)
    done = threading.Event()
    watchdog = threading.Thread(target=_watch, args=(done,), name="shutdown-watchdog", daemon=True)
    watchdog.start()
    disarm = _exit_later(SHUTDOWN_TIMEOUT_S + 2.0, EXIT_SHUTDOWN_STUCK)
    faulthandler.dump_traceback_later(SHUTDOWN_TIMEOUT_S + 1.0, exit=disarm is None)
    try:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    finally:
        done.set()
        faulthandler.cancel_dump_traceback_later()
        if disarm is not None:
            disarm()


def _watch(done: threading.Event) -> None:
    if done.wait(SHUTDOWN_TIMEOUT_S):
        return
    print(
        f"error: shutdown did not finish within {SHUTDOWN_TIMEOUT_S:g} s: exit {EXIT_SHUTDOWN_STUCK}",
        file=sys.stderr,
    )
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(EXIT_SHUTDOWN_STUCK)


class _SigEvent(ctypes.Structure):
    """``struct sigevent`` of Linux on a 64-bit machine (64 bytes), for ``SIGEV_THREAD``."""

    _fields_ = (
        ("sigev_value", ctypes.c_void_p),
        ("sigev_signo", ctypes.c_int),
        ("sigev_notify", ctypes.c_int),
        ("sigev_notify_function", ctypes.c_void_p),
        ("sigev_notify_attributes", ctypes.c_void_p),
        ("_pad", ctypes.c_int * 8),
    )


class _TimeSpec(ctypes.Structure):
    _fields_ = (("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long))


class _ITimerSpec(ctypes.Structure):
    _fields_ = (("it_interval", _TimeSpec), ("it_value", _TimeSpec))


_CLOCK_MONOTONIC = 1
_SIGEV_THREAD = 2


def _exit_later(seconds: float, status: int) -> Callable[[], None] | None:
    """Arm a timer that ends the process with ``status`` after ``seconds``, holding no interpreter lock.

    A POSIX timer of ``CLOCK_MONOTONIC`` with ``SIGEV_THREAD`` notification: at expiry the C
    library calls ``_exit(status)`` on a thread of its own, so the bound holds while another
    thread blocks in C code with the interpreter lock held. Return the function that disarms
    it, or None where it cannot be armed (not Linux on a 64-bit machine, or a call refused).
    """
    if sys.platform != "linux" or ctypes.sizeof(ctypes.c_void_p) != 8 or ctypes.sizeof(_SigEvent) != 64:
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        exit_now = ctypes.cast(libc._exit, ctypes.c_void_p).value
        event = _SigEvent(sigev_value=status, sigev_notify=_SIGEV_THREAD, sigev_notify_function=exit_now)
        timer = ctypes.c_void_p()
        if libc.timer_create(_CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer)) != 0:
            return None
        whole = int(seconds)
        spec = _ITimerSpec(it_value=_TimeSpec(whole, int((seconds - whole) * 1e9)))
        if libc.timer_settime(timer, 0, ctypes.byref(spec), None) != 0:
            libc.timer_delete(timer)
            return None
    except (AttributeError, OSError):
        return None

    def disarm() -> None:
        libc.timer_delete(timer)

    return disarm


def _params_file_of(exc: Exception, argv: Sequence[str], node_name: str | None) -> str | None:
    """The params file of ``argv`` that set the parameter ``exc`` is about, if one did."""
    if node_name is None:
        return None
    # rclpy's ParameterException text ends with ": <parameter name>"
    name = exc.name if isinstance(exc, ParameterError) else str(exc).rpartition(": ")[2]
    name = re.sub(r"\[\d+\]$", "", name)  # a table's element: the file sets the table
    return file_of(argv, node_name, name)
