"""Controller family ``p`` of the twin (a test fixture, not a law from the literature): the
test cylinder's law (:mod:`hydro_test_machine.controllers`) on each channel it commands,

    u_c = clip(kv v_ref[j] + kp (x_ref[j] - x[j]), -output_limit, output_limit)

with j the joint channel c drives. Which joint each channel drives is the parameter file's
``drives`` section (channel -> joint; the packaged ``params/p.yaml``: ``left_valve`` ->
``left``, ``right_valve`` -> ``right``); which channels a controller commands is the
controller node's ``channels`` parameter, which the node hands to the law through
:meth:`TwinPositionController.use_channels` before its first update (by default: every
channel, in the interface's order). So one controller node can run both valves, or two
nodes one valve each (``channels: [left_valve]`` and ``channels: [right_valve]``).

The object the ``hydro.controller_families`` entry point ``test_twin.p`` names is :data:`P`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from hydro_msgs_py.domain import Measurement, Reference
from hydro_msgs_py.plugins import ControllerFamily

from hydro_test_machine.controllers import _gains
from hydro_test_twin.interface import INTERFACE

P = ControllerFamily(
    machine='test_twin', family='p',
    make='hydro_test_twin.controllers:make',
    load_config='hydro_test_twin.controllers:load_config',
    params_file='hydro_test_twin:params/p.yaml',
    description="the test cylinder's proportional law with velocity feed-forward on each "
                'channel it commands (test fixture)')

SECTIONS = ('family', 'machine', 'gains', 'drives')


def _drives(section: Any, errors: list[str]) -> dict[str, str]:
    """channel -> joint, for every command channel of the twin."""
    if not isinstance(section, dict):
        errors.append('drives: must map every command channel '
                      f'({", ".join(INTERFACE.commands)}) to the joint it drives')
        return {}
    out: dict[str, str] = {}
    for channel, joint in section.items():
        if channel not in INTERFACE.commands:
            errors.append(f'drives.{channel}: unknown channel (channels: '
                          f'{", ".join(INTERFACE.commands)})')
        elif joint not in INTERFACE.joints:
            errors.append(f'drives.{channel}: {joint!r} is not a joint (joints: '
                          f'{", ".join(INTERFACE.joints)})')
        else:
            out[channel] = joint
    for channel in INTERFACE.commands:
        if channel not in section:
            errors.append(f'drives.{channel}: missing')
    return out


def load_config(family: str, path: str | Path, overrides: dict[str, Any] | None = None
                ) -> dict[str, Any]:
    """The validated configuration of a parameter file of family ``p``: ``family``,
    ``machine``, ``source``, ``gains``, ``drives``; every problem in one ``ValueError``."""
    from hydro_controllers.registry import read_controller_file
    path = Path(path)
    data, errors = read_controller_file(path, family, P.machine, SECTIONS, overrides)
    if family != P.family:
        errors.append(f'family: {family!r} is not a family of this module (p)')
    gains = _gains(data.get('gains'), errors)
    drives = _drives(data.get('drives'), errors)
    if errors:
        raise ValueError(f'{path}: ' + '; '.join(errors))
    return {'family': family, 'machine': P.machine, 'source': str(path), 'gains': gains,
            'drives': drives}


class TwinPositionController:
    """u_c = clip(kv v_ref[j] + kp (x_ref[j] - x[j])) per commanded channel c (joint j it
    drives); stateless apart from what it reports."""

    family = 'p'

    def __init__(self, kp: float, kv: float, drives: dict[str, str],
                 output_limit: float = 1.0, control_period: float = 5e-3):
        self.kp, self.kv, self.limit = float(kp), float(kv), float(output_limit)
        self.drives = dict(drives)
        self.control_period = float(control_period)
        self.use_channels(INTERFACE.commands)

    def use_channels(self, channels: Sequence[str]) -> None:
        """Command ``channels`` (names of the twin's command channels), in this order."""
        unknown = [c for c in channels if c not in self.drives]
        if unknown:
            raise ValueError(f'unknown channel(s) {", ".join(unknown)}; the twin has '
                             f'{", ".join(self.drives)}')
        self.channels = tuple(channels)
        self.joints = [INTERFACE.joints.index(self.drives[c]) for c in self.channels]
        self.reset()

    def reset(self) -> None:
        self._error = [0.0] * len(self.joints)

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        out = []
        lim = self.limit
        for k, j in enumerate(self.joints):
            self._error[k] = e = ref.position[j] - meas.position[j]
            u = self.kv * ref.velocity[j] + self.kp * e
            out.append(lim if u > lim else -lim if u < -lim else u)
        return out

    def diagnostics(self) -> dict[str, float]:
        return {f'error_{c}': e for c, e in zip(self.channels, self._error)}


def make(config: dict[str, Any], control_period: float) -> TwinPositionController:
    """The controller of a configuration of :func:`load_config`."""
    g = config['gains']
    return TwinPositionController(g['kp'], g['kv'], config['drives'],
                                  g.get('output_limit', 1.0), control_period)


__all__ = ['P', 'TwinPositionController', 'load_config', 'make']
