"""Machine models as identification sees them: signals, conditioning, simulation, files.

Each machine's identification model is a plug-in (``hydro_identification/<machine>/model.py``,
entry point ``<machine>`` of ``hydro.identification_models``, found by :func:`ident_model`).
Every model supports the generic output-error estimator, which only needs a batch simulator
and parameter names with bounds, and the diagnosis, which needs the machine's effects library
(:func:`hydro_plants.effects.effects_for`) as candidates; a model may add its own calibration
procedure (``procedure``, e.g. the crane's seed 000 Sect. 4.1).

What a model provides (the tools know nothing else of a machine): ``name``, ``signals``
(recorded signals, names of :func:`hydro_identification.signals.default_map`), ``outputs``
(the signals simulation is compared with), ``units``, ``oe_defaults`` (output-error
parameters and their bounds as multiples of the nominal value), ``recalibration`` (base
parameters no effect represents), and ``load_params``, ``write_params``, ``param_value``,
``with_values``, ``condition`` (a uniform record -> a dict with at least ``u`` (the commands),
``states`` (window starts) and ``measured`` (output name -> measured series)), ``simulator``
(a :class:`~hydro_identification.simulators.WindowSimulator`), ``candidates`` and optionally
``procedure(params, cond, period, progress)`` and ``delay_signal`` (the output whose fit
best shows when a command takes effect; default: the first pressure output, else the first
output).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import yaml



class EffectsCandidatesMixin:
    """``candidates`` from the machine's effects library and ``recalibration`` set, and
    ``write_params`` for parameter sets with ``to_dict``."""

    name = ''
    recalibration: dict[str, tuple[str, float, float]] = {}

    if TYPE_CHECKING:
        # provided by the model using the mixin (declared for the type check only, so that
        # a model without it still has no such attribute)
        def param_value(self, params: Any, name: str) -> float: ...

    def write_params(self, params, path: Path, header: str = '') -> None:
        text = yaml.safe_dump(params.to_dict(), sort_keys=False)
        path.write_text((header + '\n' if header else '') + text)

    def candidates(self, params) -> list:
        """Every effect of the library plus base-parameter re-calibrations."""
        from hydro_identification.diagnosis import Candidate
        from hydro_plants.effects import effects_for
        out = []
        for eff in effects_for(self.name).values():
            ps = eff.parameters
            out.append(Candidate(eff.name, 'effect', eff.location, [p.field for p in ps],
                                 [cast('tuple[float, float]', tuple(p.bounds)) for p in ps],
                                 [p.neutral for p in ps],
                                 [p.unit for p in ps], [p.name for p in ps]))
        for name, (unit, lo, hi) in self.recalibration.items():
            v = self.param_value(params, name)
            out.append(Candidate(name, 'recalibration', 'model', [name], [(lo * v, hi * v)],
                                 [v], [unit], [name]))
        return out


class NotExcitingError(ValueError):
    """The data do not excite some parameters enough to identify them."""


def ident_model(name: str):
    """The identification model of the installed machine ``name`` (a KeyError listing the
    known models otherwise)."""
    from hydro_msgs_py.plugins import identification_model
    return identification_model(name)


def model_names() -> tuple[str, ...]:
    """The machines with an installed identification model."""
    from hydro_msgs_py.plugins import identification_names
    return identification_names()


def delay_signal(model) -> str:
    """The output whose simulation error decides a recording's command delay."""
    name = getattr(model, 'delay_signal', None)
    if name:
        return name
    pressures = [o for o in model.outputs if o.endswith('_pressure')]
    return pressures[0] if pressures else model.outputs[0]


__all__ = ['EffectsCandidatesMixin', 'NotExcitingError', 'delay_signal', 'ident_model',
           'model_names']
