"""The pressure-coupling drive (seed 003, Ahn, Ho & Do 2011) as identification sees it: the
identification model of its plug-in (entry point ``pressure_coupling_drive`` of
``hydro.identification_models``); the generic output-error estimator calibrates it and the
diagnosis searches its effects catalogue.

Signals (names of the default topic map): the speed sensor ``velocity`` (rad/s), the torque
sensor ``force`` (the shaft torque Ta of eqs. (4), (6), N m), the HP transducer
``hp_pressure`` (Pa) and the three commands ``command_dcm_voltage`` (V), ``command_pump``
(-1, 0, 1) and ``command_brake_torque`` (N m). The three measured signals are the outputs
compared.

Windows start from the measured state: the speed (smoothed), the HP pressure (smoothed; the
gas volume is that pressure's through each candidate's accumulator, eq. (8)) and the pump's
latch (the command where it is 0 or 1, else the hysteresis of Sect. 4.2 replayed on the
measured pressure). The displacement ratio beta is not measured: each window is given the
commands of the :data:`HISTORY_TAUS` DCM time constants before it (0 V before the record's
start: the plant resets PM2 to zero displacement), and the kernel replays the
DCM (eq. (7) with the dead-zone of eq. (14) and the dcm_delay dead time) through them with each
candidate's own parameters (:func:`hydro_plants.pressure_coupling_drive.kernels.
simulate_windows`), as the cylinder's spool state is replayed.

The drive has three command channels, the window simulator one input series: the series the
simulator is given (``cond['u']``) is the sample number, and the kernel reads the three
channels of that sample from the record (``cond['inputs']``); a command delay shifts all three
alike (``shift_input`` of the numbers).

What the recordings cannot separate (so neither a fit nor a re-calibration should move both):
Ksv and the dead-zone slope m enter eq. (7) only as their product; the precharge p0 and the
gas volume V0 enter the HP pressure of eq. (8) only as V0 p0^(1/n) while the accumulator holds
gas (the precharge is not identifiable, the gas volume is); the Stribeck speed a acts only
below a few a = 0.05 rad/s, under the speed sensor's A/D step of 0.153 rad/s (the static
friction Ts is seen where the flywheel breaks away from rest: the identification schedule's
slow shaft-torque ramps).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hydro_plants.pressure_coupling_drive.params import INDEX as _INDEX, SPEC as _SPEC

from hydro_identification.models import EffectsCandidatesMixin
from hydro_identification.simulators import WindowSimulator

#: DCM time constants of commands given to each window before its start: beta forgotten to
#: exp(-20) at the nominal tau, exp(-10) at twice it (the fit's upper bound)
HISTORY_TAUS = 20.0
#: smoothing windows (s) of the window starts: cubic Savitzky-Golay; the flywheel's speed
#: forgets a start error only over J / (C + Cv) = 36 s, the accumulator's pressure never
START_SPEED_S = 0.1
START_PRESSURE_S = 0.2
#: Pa: the pump's hysteresis replayed on the smoothed pressure switches this much before the
#: thresholds (the smoother rounds the turning point of the pressure at the switch by ~0.05
#: bar; at the 10 bar/s a charge or a draw moves, 0.3 bar is 30 ms early)
LATCH_MARGIN = 0.3e5
_OUT = {'velocity': 1, 'hp_pressure': 3, 'force': 5}     # kernels.WIN_W, WIN_PS, WIN_TA


def pump_commands(raw: np.ndarray) -> np.ndarray:
    """The recorded pump channel as the model's command (the adapter's reading): -1 below
    -0.5, 1 above 0.5, else 0."""
    raw = np.asarray(raw, dtype=np.float64)
    return np.where(raw < -0.5, -1.0, np.where(raw > 0.5, 1.0, 0.0))


def pump_latch(commands: np.ndarray, hp: np.ndarray, on_pressure: float, off_pressure: float,
               initial: float, margin: float = LATCH_MARGIN) -> np.ndarray:
    """The pump's latch at the start of every period: the last period's command where it was
    0 or 1, else the hysteresis of Ahn et al. 2011, Sect. 4.2 (off at or above
    ``off_pressure``, on at or below ``on_pressure``) on the measured pressure ``hp``,
    ``margin`` before each threshold (:data:`LATCH_MARGIN`);
    ``initial`` before the first period."""
    n = len(commands)
    out = np.empty(n)
    latch = 1.0 if initial > 0.5 else 0.0
    for k in range(n):
        if k > 0:
            c = commands[k - 1]
            if c >= 0.0:
                latch = c
            elif latch > 0.5 and hp[k] >= off_pressure - margin:
                latch = 0.0
            elif latch < 0.5 and hp[k] <= on_pressure + margin:
                latch = 1.0
        out[k] = latch
    return out


class DriveIdentModel(EffectsCandidatesMixin):
    """The pressure-coupling drive (hydro_plants.pressure_coupling_drive, seed 003).

    Parameter names are those of the kernel's flat vector (``params.VECTOR_FIELDS``): the
    losses ``leakage``, ``loss_torque``, ``loss_viscous``, ``loss_torque_ratio`` (Cs, T0, Cv,
    Cf of eqs. (3)-(6)), the DCM ``dcm_time_constant``, ``dcm_gain``, ``deadzone_positive``,
    ``deadzone_negative`` (tau, Ksv, bp, bn of eqs. (7), (14)), the flywheel ``inertia``,
    ``coulomb``, ``viscous`` (J, Tc, C of eqs. (10)-(11)), the accumulator ``gas_volume``,
    ``polytropic_exponent`` (V0, n of eq. (8)), and the effect fields
    (``dcm_delay.delay``, ...)."""

    name = 'pressure_coupling_drive'
    signals = ('velocity', 'force', 'hp_pressure', 'command_dcm_voltage', 'command_pump',
               'command_brake_torque')
    outputs = ('velocity', 'force', 'hp_pressure')
    units = {'velocity': 'rad/s', 'force': 'N m', 'hp_pressure': 'Pa',
             'command_dcm_voltage': 'V', 'command_pump': '1', 'command_brake_torque': 'N m'}
    # the shaft torque responds first to a DCM command
    delay_signal = 'force'
    oe_defaults = _SPEC.identification_bounds()
    recalibration = _SPEC.recalibration()
    recalibration_groups = _SPEC.recalibration_groups()

    def load_params(self, path: str | Path | None):
        from hydro_plants.pressure_coupling_drive.params import load_drive_params
        return load_drive_params(path)

    def param_value(self, params, name: str) -> float:
        if name not in _INDEX:
            raise KeyError(f'model {self.name} has no parameter {name!r}')
        return float(params.vector()[_INDEX[name]])

    def with_values(self, params, values: dict[str, float]):
        """A parameter set with these vector entries (what a fit estimated)."""
        from hydro_plants.paramfile import ParameterError
        import dataclasses
        changes: dict[str, float] = {}
        effects = {n: dict(v) for n, v in params.effects.items()}
        lib = {e.name: e for e in _effects()}
        for name, v in values.items():
            if name not in _INDEX:
                raise KeyError(f'model {self.name} has no parameter {name!r}')
            if '.' in name:
                eff, key = name.split('.', 1)
                vals = effects.setdefault(eff, {p.name: p.neutral for p in lib[eff].parameters})
                vals[key] = float(v)
            elif name == 'pump_flow':
                raise ParameterError('pump_flow is derived from the pump section (eta_v1 D1 '
                                     'n1); estimate those instead')
            else:
                changes[name] = float(v)
        return dataclasses.replace(params, effects=effects, **changes)

    def condition(self, uni, params, smoother: str = 'rts') -> dict[str, np.ndarray]:
        """The window starts (N, 6) [0, speed, 0, ps, pump latch, torque] from the smoothed
        speed and HP pressure, the record's inputs (N, 4) [u, pump, brake, 0] and the sample
        numbers as ``u``; measured: the three readings as recorded."""
        from hydro_identification.conditioning import derivatives
        h = uni.period
        v = uni.values
        speed = np.asarray(v['velocity'], dtype=np.float64)
        torque = np.asarray(v['force'], dtype=np.float64)
        hp = np.asarray(v['hp_pressure'], dtype=np.float64)
        w_s, w_dot, _ = derivatives(speed, h, method='savgol', window_s=START_SPEED_S)
        ps_s, _, _ = derivatives(hp, h, method='savgol', window_s=START_PRESSURE_S)
        t_s, _, _ = derivatives(torque, h, method='savgol', window_s=START_SPEED_S)
        umax = params.command_range
        u = np.clip(np.asarray(v['command_dcm_voltage'], dtype=np.float64), -umax, umax)
        pump = pump_commands(v['command_pump'])
        brake = np.clip(np.asarray(v['command_brake_torque'], dtype=np.float64), 0.0, None)
        n = len(u)
        inputs = np.zeros((n, 4))
        inputs[:, 0], inputs[:, 1], inputs[:, 2] = u, pump, brake
        latch = pump_latch(pump, ps_s, params.pump_on_pressure, params.pump_off_pressure,
                           float(params.initial_pump_on))
        states = np.column_stack([np.zeros(n), w_s, np.zeros(n), ps_s, latch, t_s])
        return {'u': np.arange(n, dtype=np.float64), 'inputs': inputs, 'states': states,
                'qd': w_s, 'qdd': w_dot, 'dcm_voltage': u,
                'measured': {'velocity': speed, 'force': torque, 'hp_pressure': hp}}

    def simulator(self, params, cond: dict, period: float, window_s: float | None,
                  burn_in_s: float = 0.0):
        from hydro_plants.pressure_coupling_drive import kernels as K
        from hydro_plants.pressure_coupling_drive.effects import MAX_DELAY
        # the record's inputs and, last, the neutral one (0 V, the adapter's neutral) that
        # stands for the periods before the record: a record starts with PM2 at zero
        # displacement, as the plant resets
        inputs = np.ascontiguousarray(np.vstack([cond['inputs'], np.zeros((1, 4))]))
        last = len(inputs) - 2

        def numbers(x: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(np.clip(np.rint(x), 0, last).astype(np.int64))

        def history_kernel(x0, before, u, tau, pv, dt, nsub):
            # the periods before each window counted back from its first sample (the
            # simulator's clamped numbers would repeat the record's first command)
            w = numbers(u)
            h = before.shape[1]
            past = w[:, :1] - h + np.arange(h)[None, :]
            past = np.ascontiguousarray(np.where(past < 0, last + 1, past))
            return K.simulate_windows(x0, past, w, inputs, pv, dt, nsub)

        def kernel(x0, u, tau, pv, dt, nsub):
            return history_kernel(x0, np.zeros((u.shape[0], 0)), u, tau, pv, dt, nsub)

        history = max(HISTORY_TAUS * params.dcm_time_constant, 2.0 * MAX_DELAY)
        return WindowSimulator(
            kernel, params.vector(), _INDEX, cond['states'], cond['u'], period,
            params.substeps, {k: (lambda s, i=i: s[..., i]) for k, i in _OUT.items()},
            window_s, burn_in_s=burn_in_s,
            sensors={'velocity': (_OUT['velocity'], 'sensor_bias.speed', None),
                     'force': (_OUT['force'], 'sensor_bias.torque', None),
                     'hp_pressure': (_OUT['hp_pressure'], 'sensor_bias.pressure', None)},
            history_kernel=history_kernel, history_s=history)


def _effects():
    from hydro_plants.pressure_coupling_drive.effects import EFFECTS
    return EFFECTS


MODEL = DriveIdentModel()

__all__ = ['DriveIdentModel', 'HISTORY_TAUS', 'MODEL', 'pump_commands', 'pump_latch']
