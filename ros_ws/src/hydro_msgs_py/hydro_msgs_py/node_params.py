"""Start-up parameters of the hydro nodes.

:func:`read_parameters`: every parameter is declared with a description and what it allows
(:class:`Param` with a :class:`Rule`: :func:`number`, :func:`integer`, :func:`boolean`,
:func:`text`), read once and checked; a bad one (wrong type, out of range, unknown name) is a
:class:`StartupParameterError` whose message is one line naming the parameter and what it
allows. Later changes through ``ros2 param set`` are refused with the reason "parameters are
read at start-up" (:data:`READ_AT_START_UP`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

READ_AT_START_UP = ('parameters are read at start-up: restart the node with '
                    '--ros-args -p NAME:=VALUE to change them')


class StartupParameterError(ValueError):
    """A node parameter the node cannot start with; the message is one line."""


def startup_errors() -> tuple[type[Exception], ...]:
    """What a node's start-up raises for a bad parameter: ours, and rclpy's own (e.g.
    ``use_sim_time:=abc``, refused while rclpy's ``Node`` declares it)."""
    from rclpy.exceptions import ParameterException
    return (StartupParameterError, ParameterException)


def startup_error_text(exc: Exception) -> str:
    """The one line to print for an exception of :func:`startup_errors`."""
    if isinstance(exc, StartupParameterError):
        return str(exc)
    return one_line(f'bad parameter: {exc}')


def one_line(text: object) -> str:
    """``text`` on one line (line breaks of multi-line messages become '; ')."""
    return '; '.join(part.strip() for part in str(text).splitlines() if part.strip())


@dataclass(frozen=True)
class Rule:
    """What a parameter allows (``allowed``, said in error messages and in its descriptor)
    and how its value is converted (``convert`` raises ValueError when it is not allowed)."""

    allowed: str
    convert: Callable[[Any], Any]

    def __call__(self, value: Any) -> Any:
        return self.convert(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def number(minimum: float | None = None, positive: bool = False, unit: str = '',
           note: str = '') -> Rule:
    """A finite number (integers accepted: ``-p duration:=20`` is 20.0); ``positive``: > 0;
    ``minimum``: >= minimum."""
    what = 'a number' + (f' of {unit}' if unit else '')
    if positive:
        what += ' > 0'
    elif minimum is not None:
        what += f' >= {minimum:g}'
    if note:
        what += f' ({note})'

    def convert(value: Any) -> float:
        if not _is_number(value) or not math.isfinite(value):
            raise ValueError
        value = float(value)
        if (positive and not value > 0) or (minimum is not None and value < minimum):
            raise ValueError
        return value
    return Rule(what, convert)


def integer(minimum: int | None = None, note: str = '') -> Rule:
    what = 'an integer' + (f' >= {minimum}' if minimum is not None else '')
    if note:
        what += f' ({note})'

    def convert(value: Any) -> int:
        if not _is_number(value) or not math.isfinite(value) or value != int(value):
            raise ValueError
        value = int(value)
        if minimum is not None and value < minimum:
            raise ValueError
        return value
    return Rule(what, convert)


def boolean() -> Rule:
    def convert(value: Any) -> bool:
        if not isinstance(value, bool):
            raise ValueError
        return value
    return Rule('true or false', convert)


def text(choices: tuple[str, ...] | list[str] | None = None, note: str = '') -> Rule:
    """A string (a bare number is taken as its text); ``choices``: one of them."""
    if choices:
        what = 'one of ' + ', '.join(choices)
    else:
        what = 'a string' + (f' ({note})' if note else '')

    def convert(value: Any) -> str:
        if _is_number(value):
            value = str(value)
        if not isinstance(value, str):
            raise ValueError
        if choices and value not in choices:
            raise ValueError
        return value
    return Rule(what, convert)


def machine_parameter(namespace: str, description: str) -> 'Param':
    """The ``machine`` parameter of a node running in ``namespace``: one of the installed
    machines (:mod:`hydro_msgs_py.plugins`); by default the machine whose namespace the node
    runs in (``-r __ns:=/crane``), or the only installed one."""
    from hydro_msgs_py.plugins import PluginError, default_machine, machine_names
    try:
        default = default_machine(namespace)
    except PluginError:
        default = ''
    return Param(default, text(machine_names()),
                 description + " (default: the machine of the node's namespace)")


@dataclass(frozen=True)
class Param:
    """A start-up parameter: ``default`` (or a function of the values read before it),
    its ``rule`` and a ``description`` (shown by ``ros2 param describe``)."""

    default: Any
    rule: Rule
    description: str


def bad_parameter(name: str, value: Any, allowed: str) -> StartupParameterError:
    return StartupParameterError(one_line(f'bad parameter {name!r}: {value!r} is not allowed; '
                                          f'expected {allowed}'))


def _refuse_changes(params) -> Any:
    from rcl_interfaces.msg import SetParametersResult
    return SetParametersResult(successful=False, reason=READ_AT_START_UP)


def read_parameters(node: Any, spec: dict[str, Param]) -> dict[str, Any]:
    """Declare, read and check the parameters of ``spec`` (in its order) on ``node``; returns
    ``{name: value}``; a value given in another type than the one it is read as (an integer
    for a number of seconds) is set to the value read, so ``ros2 param get`` shows what the
    node uses.

    Also declares ``parameter_services`` (bool, default true: serve the standard parameter
    services, so that ``ros2 param list/get/dump/describe`` work) and starts them; then every
    later change is refused (:data:`READ_AT_START_UP`). Raises :class:`StartupParameterError`
    (one line) for a value its rule does not allow, for a value rclpy refuses, and for a
    parameter given to the node that it does not know (a typo would otherwise be ignored)."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import ParameterException
    from rclpy.parameter import Parameter
    spec = {**spec, 'parameter_services': Param(
        True, boolean(), 'serve the standard parameter services (ros2 param list/get/dump)')}
    values: dict[str, Any] = {}
    for name, p in spec.items():
        default = p.default(values) if callable(p.default) else p.default
        descriptor = ParameterDescriptor(description=p.description,
                                         additional_constraints=p.rule.allowed,
                                         dynamic_typing=True)
        try:
            value = node.declare_parameter(name, default, descriptor).value
        except ParameterException as exc:
            raise StartupParameterError(one_line(f'bad parameter {name!r}: {exc}')) from None
        try:
            values[name] = p.rule(value)
        except (ValueError, TypeError):
            raise bad_parameter(name, value, p.rule.allowed) from None
        if type(values[name]) is not type(value):   # e.g. duration:=20 is held as 20.0
            node.set_parameters([Parameter(name, value=values[name])])
    overrides = getattr(node, '_parameter_overrides', {}) or {}
    unknown = sorted(n for n in overrides
                     if not node.has_parameter(n) and not n.startswith('qos_overrides.'))
    if unknown:
        raise StartupParameterError(
            f"unknown parameter{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(repr(n) for n in unknown)}; known: {', '.join(spec)}")
    if values['parameter_services']:
        from rclpy.parameter_service import ParameterService
        node._parameter_service = ParameterService(node)
    node.add_on_set_parameters_callback(_refuse_changes)
    return values
