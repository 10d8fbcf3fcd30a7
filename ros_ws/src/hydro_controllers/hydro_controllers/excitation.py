"""Identification experiments: periodic valve inputs, as seed 000 Sect. 4.1 records them.

La Hera & Ortiz Morales (2015) calibrate the crane from "periodic valve inputs" (three data
sets, Fig. 6). :class:`PeriodicExcitation` plays a schedule of sine segments of several
amplitudes and frequencies on the valve, plus a weak proportional pull towards a centre angle
so the boom stays inside its stroke (lowering is slower than lifting with the same opening,
so a pure periodic input would drift to the upper stop). The reference is ignored.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from hydro_msgs_py.domain import Measurement, Reference


@dataclass
class ExcitationSegment:
    amplitude: float   # valve command amplitude (normalised)
    frequency: float   # Hz
    duration: float    # s


DEFAULT_SCHEDULE = [ExcitationSegment(0.25, 0.5, 10.0), ExcitationSegment(0.5, 1.0, 10.0),
                    ExcitationSegment(0.8, 0.4, 10.0), ExcitationSegment(0.4, 2.0, 10.0)]


class PeriodicExcitation:
    """u = A_i sin(2 pi f_i t) + kp (c(t) - q), segment by segment (repeating); the centre
    c(t) = centre + sweep sin(2 pi t / schedule length) moves the boom over its range, so
    gravity terms at different angles (th2 vs th3 of A3) can be told apart."""

    family = 'excitation'

    def __init__(self, schedule: list[ExcitationSegment] | None = None, centre: float = 0.45,
                 kp: float = 1.5, offset: float = 0.0, sweep: float = 0.3):
        self.schedule = schedule or list(DEFAULT_SCHEDULE)
        self.centre = centre
        self.sweep = sweep
        self.kp = kp
        self.offset = offset
        self.period = sum(s.duration for s in self.schedule)

    def reset(self) -> None:
        pass

    def command(self, t: float, q: float) -> float:
        tau = t % self.period
        for seg in self.schedule:
            if tau < seg.duration:
                break
            tau -= seg.duration
        u = seg.amplitude * math.sin(2 * math.pi * seg.frequency * tau)
        centre = self.centre + self.sweep * math.sin(2 * math.pi * t / self.period)
        u += self.kp * (centre - q) + self.offset
        return max(-1.0, min(1.0, u))

    channels: tuple[str, ...] = ()
    per_channel: dict[str, tuple['PeriodicExcitation', int]] = {}

    def use_channels(self, channels: tuple[str, ...]) -> None:
        """Command these channels (the controller node's ``channels``): each with its own
        settings from the file's ``channels`` section (``{channel: {joint: index, centre, kp,
        offset, sweep, schedule}}``, unnamed keys as the file's top level), else with the
        top-level settings, pulled towards its own joint (``joint``: the index in the joint
        state; default the channel's place in ``channels``, the first joint beyond the
        joints measured)."""
        self.channels = tuple(channels)

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        if len(self.channels) <= 1:
            return [self.command(t, meas.position[0])]
        out = []
        for k, name in enumerate(self.channels):
            law, joint = self.per_channel.get(name, (self, k))
            out.append(law.command(t, meas.position[min(joint, len(meas.position) - 1)]))
        return out


EXPERIMENTS = ('excitation',)


def packaged_experiment_file(machine: str, name: str = 'excitation'):
    """The packaged identification-experiment file of ``machine`` (what its plug-in names as
    ``excitation``), or None when the machine uses the library default (the valve inputs
    below, in the crane's units)."""
    from hydro_msgs_py.plugins import machine as _machine, package_file
    if name not in EXPERIMENTS:
        raise ValueError(f'unknown experiment {name!r}; known: {EXPERIMENTS}')
    ref = _machine(machine).excitation
    return package_file(ref) if ref else None


def _excitation(cfg: dict, where: str) -> PeriodicExcitation:
    unknown = set(cfg) - {'centre', 'kp', 'offset', 'sweep', 'schedule', 'family', 'channels',
                          'joint'}
    if unknown:
        raise ValueError(f'{where}: unknown keys {sorted(unknown)}')
    try:
        schedule = [ExcitationSegment(float(s['amplitude']), float(s['frequency']),
                                      float(s['duration'])) for s in cfg.get('schedule') or []]
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f'{where}: schedule entries need amplitude, frequency, '
                         f'duration ({exc})') from None
    return PeriodicExcitation(schedule or None, float(cfg.get('centre', 0.45)),
                              float(cfg.get('kp', 1.5)), float(cfg.get('offset', 0.0)),
                              float(cfg.get('sweep', 0.3)))


def make_experiment(name: str, params_file: str | None = None) -> PeriodicExcitation:
    """An identification experiment by name; its optional YAML file holds
    ``{centre: rad, sweep: rad, kp: 1/rad, offset: -,
    schedule: [{amplitude, frequency, duration}, ...]}`` and, for a machine of several
    command channels, optionally ``channels: {<channel>: {joint: index, ...the same keys}}``
    (per channel; keys it does not name are the top level's)."""
    if name not in EXPERIMENTS:
        raise ValueError(f'unknown experiment {name!r}; known: {EXPERIMENTS}')
    if not params_file:
        return PeriodicExcitation()
    import yaml
    with open(params_file) as f:
        cfg = yaml.safe_load(f) or {}
    if not isinstance(cfg, dict):
        raise ValueError(f'{params_file}: must hold a mapping')
    law = _excitation(cfg, str(params_file))
    channels = cfg.get('channels') or {}
    if not isinstance(channels, dict):
        raise ValueError(f'{params_file}: channels must map channel names to settings')
    per: dict[str, tuple[PeriodicExcitation, int]] = {}
    for k, (channel, own) in enumerate(channels.items()):
        if not isinstance(own, dict):
            raise ValueError(f'{params_file}: channels.{channel} must be a mapping')
        top = {key: v for key, v in cfg.items() if key not in ('channels', 'family')}
        joint = own.get('joint', k)
        if isinstance(joint, bool) or not isinstance(joint, int) or joint < 0:
            raise ValueError(f'{params_file}: channels.{channel}.joint must be an index >= 0')
        per[str(channel)] = (_excitation({**top, **own}, f'{params_file}: channels.{channel}'),
                             joint)
    law.per_channel = per
    return law
