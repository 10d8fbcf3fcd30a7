"""Machine models as identification sees them: signals, conditioning, simulation, files.

One adapter per model id. The crane adapter also carries the paper's calibration procedure
(seed 000 Sect. 4.1); every adapter supports the generic output-error estimator, which only
needs a batch simulator and parameter names with bounds.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from hydro_identification.simulators import WindowSimulator


class CraneIdentModel:
    """The forestry crane boom (hydro_plants.forestry_crane) for identification."""

    name = 'forestry_crane'
    signals = ('position', 'chamber_a_pressure', 'chamber_b_pressure', 'command')
    outputs = ('position', 'chamber_a_pressure', 'chamber_b_pressure')
    units = {'position': 'rad', 'chamber_a_pressure': 'Pa', 'chamber_b_pressure': 'Pa',
             'command': '1'}
    # generic output-error defaults: name -> (low, high) as multiples of the nominal value
    oe_defaults = {'bulk_modulus': (0.4, 1.5), 'flow_gain_extend': (0.3, 3.0),
                   'flow_gain_retract': (0.3, 3.0), 'coulomb': (0.0, 4.0),
                   'viscous': (0.1, 4.0)}

    def load_params(self, path: str | Path | None):
        from hydro_plants.forestry_crane import load_crane_params
        return load_crane_params(path)

    def write_params(self, params, path: Path, header: str = '') -> None:
        text = yaml.safe_dump(params.to_dict(), sort_keys=False)
        path.write_text((header + '\n' if header else '') + text)

    def param_value(self, params, name: str) -> float:
        from hydro_plants.forestry_crane.params import INDEX
        return float(params.vector()[INDEX[name]])

    def with_values(self, params, values: dict[str, float]):
        rb = {k: v for k, v in values.items() if k in ('th1', 'th2', 'th3', 'th4')}
        other = {k: v for k, v in values.items() if k not in rb}
        if rb:
            th = dict(zip(('th1', 'th2', 'th3', 'th4'), params.theta))
            th.update(rb)
            other['rigid_body'] = th
        return params.replace(**other)

    def condition(self, uni, params, smoother: str = 'rts') -> dict[str, np.ndarray]:
        """q, q', q'' by the smoother; pA', pB' by Savitzky-Golay; states (N, 4)."""
        from hydro_identification.conditioning import derivatives
        h = uni.period
        v = uni.values
        res = 2 * math.pi / params.encoder_counts_per_rev
        # an incremental encoder reports the lower edge of its count: centre it
        q, qd, qdd = derivatives(v['position'] + 0.5 * res, h, method=smoother,
                                 resolution=res)
        pa, pa_dot, _ = derivatives(v['chamber_a_pressure'], h, method='savgol')
        pb, pb_dot, _ = derivatives(v['chamber_b_pressure'], h, method='savgol')
        u = np.clip(v['command'], -1.0, 1.0)
        states = np.column_stack([q, qd, v['chamber_a_pressure'], v['chamber_b_pressure']])
        return {'q': q, 'qd': qd, 'qdd': qdd, 'pa': v['chamber_a_pressure'], 'pa_dot': pa_dot,
                'pb': v['chamber_b_pressure'], 'pb_dot': pb_dot, 'u': u, 'states': states}

    def simulator(self, params, cond: dict, period: float, window_s: float | None,
                  burn_in_s: float = 0.0):
        from hydro_plants.forestry_crane import kernels as K
        from hydro_plants.forestry_crane.params import INDEX
        # windows start from measurements [reading, q', pA, pB]: the kernel turns them into
        # full states with each candidate's own parameters (sensor bias, backlash, ...), and
        # the simulated position is the sensor's reading, as measured
        from hydro_plants.effects import measured_position
        return WindowSimulator(
            K.simulate_batch, params.vector(), INDEX, cond['states'], cond['u'], period,
            params.substeps,
            {'position': measured_position, 'chamber_a_pressure': lambda s: s[..., 2],
             'chamber_b_pressure': lambda s: s[..., 3]}, window_s, burn_in_s=burn_in_s)

    # base parameters whose error no effect of the library represents (re-calibration)
    recalibration = {'bulk_modulus': ('Pa', 0.6, 1.5), 'flow_gain_extend': ('m^3/(s sqrt(Pa))',
                                                                             0.6, 1.5)}

    def candidates(self, params) -> list:
        """Every effect of the library plus base-parameter re-calibrations."""
        from hydro_identification.diagnosis import Candidate
        from hydro_plants.effects import effects_for
        out = []
        for eff in effects_for(self.name).values():
            ps = eff.parameters
            out.append(Candidate(eff.name, 'effect', eff.location, [p.field for p in ps],
                                 [tuple(p.bounds) for p in ps], [p.neutral for p in ps],
                                 [p.unit for p in ps], [p.name for p in ps]))
        for name, (unit, lo, hi) in self.recalibration.items():
            v = self.param_value(params, name)
            out.append(Candidate(name, 'recalibration', 'model', [name], [(lo * v, hi * v)],
                                 [v], [unit], [name]))
        return out

    def procedure(self, params, cond, period, progress: Callable[[str], None]):
        from hydro_identification.crane_procedure import calibrate
        return calibrate(params, cond, period, progress=progress)


MODELS: dict[str, Any] = {'forestry_crane': CraneIdentModel()}


def ident_model(name: str):
    if name not in MODELS:
        raise KeyError(f'unknown model {name!r}; known: {sorted(MODELS)}')
    return MODELS[name]
