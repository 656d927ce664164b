"""Node parameters declared from their single source and bound to a validated configuration.

:class:`ParameterBinder` declares a node's parameters
(:func:`thrust_estimator.config.parameters.node_parameters`: default, description and range
from the ``describe()`` of its config classes) and keeps a validated, frozen configuration
built from them. A change at run time is validated as a whole (the candidate parameter set
goes through the same ``build`` function); a refused change is answered with the one-line
ParameterError text and the node keeps its last good configuration; a parameter the node
does not declare is refused as "is not a known parameter", and a table or coefficient that a
named ``propeller.series`` would ignore as "propeller.series is set"
(:func:`~thrust_estimator.config.parameters.check_series_edit`).  Validation is total: any
exception of ``build`` (an overflow, a division by zero of an unforeseen set) is a refusal with
a one-line reason, never an unanswered request.  An integer given for a floating-point parameter
(a YAML ``7``, ``set_parameters`` with an int) is taken as that float, in the params file and at
run time, so the parameter keeps its type DOUBLE (DOUBLE_ARRAY for a list).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, Generic, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from thrust_estimator.config import unflatten
from thrust_estimator.config.parameters import NodeParameter, check_series_edit
from thrust_estimator.core.errors import ParameterError, ThrustEstimatorError
from thrust_estimator.core.validation import unknown_key

__all__ = ["ParameterBinder", "descriptor", "parameter_overrides", "refusal"]

T = TypeVar("T")


def _ros_value(value: Any) -> Any:
    """Parameter values as rclpy accepts them (lists of floats stay lists)."""
    if isinstance(value, tuple):
        return list(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


_INT64 = (-(2**63), 2**63 - 1)
_FLOAT_KINDS = ("float", "float_array", "float_list")


def refusal(exc: BaseException, names: Sequence[str] = ()) -> str:
    """The one-line reason of a refused change: a domain error's own text, else ``names: type: text``."""
    if isinstance(exc, ThrustEstimatorError):
        text = str(exc)
    else:
        where = ", ".join(names) or "parameters"
        text = f"{where}: refused, the values cannot be computed with ({type(exc).__name__}: {exc})"
    return (text.splitlines() or [type(exc).__name__])[0]


def _is_float(p: NodeParameter) -> bool:
    if p.spec is not None:
        return p.spec.kind in _FLOAT_KINDS
    default = p.default
    if isinstance(default, (list, tuple)):
        return bool(default) and all(isinstance(v, float) for v in default)
    return isinstance(default, float)


def _as_double(param: Parameter) -> Parameter:
    """``param`` with an INTEGER value as DOUBLE, an INTEGER_ARRAY as DOUBLE_ARRAY; others unchanged."""
    if param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if param.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    return param


_RCLPY_OWN: Mapping[str, Any] = {"use_sim_time": False, "start_type_description_service": True}
"""The parameters that rclpy declares on every node, with the value it gives them."""


def parameter_overrides(node: Node) -> dict[str, Any]:
    """The values that the node's ``--ros-args`` (params files, ``-p``) and ``parameter_overrides`` set.

    What decides the parameters a node declares (its ``joint_names`` and ``joints.<joint>.*``
    keys), read before the binder declares them. The node is created with
    :attr:`ParameterBinder.NODE_OPTIONS`, so rclpy has declared each override under its name
    (``automatically_declare_parameters_from_overrides``); these are the node's parameters then,
    less rclpy's own (``use_sim_time``...) where they keep rclpy's value.
    """
    names = node.list_parameters([], 0).names  # depth 0: every name, however dotted
    values = {p.name: p.value for p in node.get_parameters(names)}
    return {
        name: value for name, value in values.items() if name not in _RCLPY_OWN or value != _RCLPY_OWN[name]
    }


def descriptor(p: NodeParameter) -> ParameterDescriptor:
    """The ROS descriptor of ``p``: its description, range (doubles or integers) and read-only flag.

    Dynamically typed, so a YAML ``7`` is accepted for a double; rclpy enforces the range, the
    node's ``build`` the exact rule (e.g. a strict ``> 0``).
    """
    d = ParameterDescriptor(
        name=p.name, description=p.description, read_only=p.read_only, dynamic_typing=True
    )
    if p.bounds is not None:
        low, high = p.bounds
        if p.integer:
            d.integer_range = [
                IntegerRange(
                    from_value=int(low) if math.isfinite(low) else _INT64[0],
                    to_value=int(high) if math.isfinite(high) else _INT64[1],
                    step=0,
                )
            ]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    return d


def _take_overrides(node: Node) -> dict[str, Parameter]:
    """Undeclare the overrides that rclpy declared on ``node`` (:func:`parameter_overrides`); return them.

    The binder declares again those it knows, with their descriptors; the others stay
    undeclared, as rclpy leaves an override that no declaration takes (``--ros-args`` are
    checked for unknown keys before ``rclpy.init``: :mod:`thrust_estimator.config.ros_args`).
    """
    taken = {name: node.get_parameter(name) for name in parameter_overrides(node) if name not in _RCLPY_OWN}
    for name in taken:
        node.undeclare_parameter(name)
    return taken


class ParameterBinder(Generic[T]):
    """Declare a node's parameters and keep the configuration built from them.

    ``parameters`` are the node's :class:`NodeParameter` (``node_parameters(NODE_NAME)``: the
    node's own name, not a remapped one).  ``build(nested) -> T`` validates the complete nested
    mapping of the parameters that are not read-only and returns the frozen configuration
    (raising ParameterError on a bad value); the read-only ones are in :attr:`fixed`.
    ``on_change(new)`` runs after a change was accepted and applied.  Create the node with
    :attr:`NODE_OPTIONS` so that setting an unknown name reaches the binder and is refused with
    "is not a known parameter" (rclpy's own refusal names no rule), and bind before the node
    declares any parameter of its own: every parameter declared then, besides rclpy's own, is
    an override (:func:`parameter_overrides`).
    """

    NODE_OPTIONS: ClassVar[dict[str, Any]] = {
        "allow_undeclared_parameters": True,
        "automatically_declare_parameters_from_overrides": True,
    }
    """``rclpy.node.Node`` keyword arguments of a node that binds its parameters (the overrides are
    declared, so that :func:`parameter_overrides` reads them through rclpy's public API)."""

    def __init__(
        self,
        node: Node,
        parameters: Sequence[NodeParameter],
        build: Callable[[Mapping[str, Any]], T],
        *,
        on_change: Callable[[T], None] | None = None,
    ) -> None:
        self._node = node
        self._build = build
        self._on_change = on_change
        self._names: list[str] = []
        self._pending: T | None = None
        self._doubles = {p.name for p in parameters if _is_float(p)}
        self.apply_failures = 0
        """Accepted changes the node could not put in use (it kept its last good configuration)."""
        self.fixed: dict[str, Any] = {}
        """Values of the read-only parameters (fixed at start-up)."""
        overrides = _take_overrides(node)
        for p in parameters:
            given = overrides.pop(p.name, None)
            if given is None:
                value = _ros_value(p.default)
            else:  # the params file's or -p value: an int for a float is that float
                value = (_as_double(given) if p.name in self._doubles else given).value
            value = node.declare_parameter(p.name, value, descriptor(p), ignore_override=True).value
            if p.read_only:
                self.fixed[p.name] = value
            else:
                self._names.append(p.name)
        self._values: dict[str, Any] = {n: node.get_parameter(n).value for n in self._names}
        try:
            self.value: T = build(unflatten(self._values))
        except ThrustEstimatorError:
            raise
        except Exception as exc:  # total at start-up too: one line, not a traceback
            raise ParameterError("parameters", "<start-up values>", refusal(exc)) from None
        node.add_pre_set_parameters_callback(self._coerce)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)
        self._batch_set_parameters_service()

    @property
    def names(self) -> list[str]:
        """Dotted names of every declared parameter."""
        return list(self._names)

    def nested(self) -> dict[str, Any]:
        """The current parameter values as a nested mapping."""
        return unflatten(self._values)

    def _batch_set_parameters_service(self) -> None:
        """Make ``/<node>/set_parameters`` validate the parameters of one request as one candidate set.

        rclpy's service sets them one by one (``set_parameters_atomically([p])`` each), so a
        consistent change of a table (``propeller.forward.{j,kt,kq}``) is refused key by key.
        Here a request of several parameters is first tried as one atomic change; only if
        that is refused are they set one by one as rclpy does (each result its own reason).
        """
        name = f"{self._node.get_name()}/set_parameters"  # as rclpy's ParameterService names it
        for service in self._node.services:
            if service.srv_name == name:
                original = service.callback

                def batch(request: Any, response: Any, original: Any = original) -> Any:
                    params = [Parameter.from_parameter_msg(p) for p in request.parameters]
                    if len(params) > 1:
                        try:
                            result = self._node.set_parameters_atomically(params)
                        except ParameterException:
                            result = SetParametersResult(successful=False)
                        if result.successful:
                            response.results = [SetParametersResult(successful=True) for _ in params]
                            return response
                    return original(request, response)

                service.callback = batch
                return

    def _coerce(self, params: list[Parameter]) -> list[Parameter]:
        return [_as_double(p) if p.name in self._doubles else p for p in params]

    def _validate(self, params: Sequence[Parameter]) -> SetParametersResult:
        candidate = dict(self._values)
        for p in params:
            if p.name not in candidate:
                if p.name in self.fixed or self._node.has_parameter(p.name):
                    continue  # read-only (rclpy refuses it) or e.g. use_sim_time: not ours to judge
                return SetParametersResult(successful=False, reason=str(unknown_key(p.name, p.value)))
            if p.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False, reason=f"{p.name}: cannot be undeclared")
            candidate[p.name] = p.value
        try:
            nested = unflatten(candidate)
            check_series_edit([p.name for p in params if p.name in self._values], nested)
            built = self._build(nested)
        except Exception as exc:  # total: any failure is a refusal, never an unanswered request
            return SetParametersResult(successful=False, reason=refusal(exc, [p.name for p in params]))
        self._pending = built
        return SetParametersResult(successful=True)

    def _apply(self, params: Sequence[Parameter]) -> None:
        changed = False
        for p in params:
            if p.name in self._values:
                self._values[p.name] = p.value
                changed = True
        if not changed or self._pending is None:
            return
        old, self.value = self.value, self._pending
        self._pending = None
        if self._on_change is not None:
            try:
                self._on_change(self.value)
            except Exception as exc:  # the node keeps its last good configuration
                self.value = old
                self.apply_failures += 1
                self._node.get_logger().error(
                    f"parameter change not applied, keeping the last good configuration: {refusal(exc)}"
                )
