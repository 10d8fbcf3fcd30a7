"""The bench program of the pressure-coupling drive: what the bench PC of Ahn, Ho & Do 2011
(seed 003, Sect. 4.1-4.2) did besides the speed control.

* **Pump P1**: on until the HP pressure ps reaches 150 bar, then off until ps falls to 125 bar
  (Sect. 4.2), switched on the **measured** ``hp`` pressure (the bench's transducer), one
  command per period: 1 (on) or 0 (off). The latch starts on when the first reading is below
  the off pressure, off otherwise (``initial: first_reading``), or as the file says (``on``,
  ``off``). ``mode: plant`` sends -1 instead (the plant's own pressure switch, the model's
  automatic mode); ``mode: on`` / ``off`` force the pump.
* **Brake**: the reducing-valve brake torque (Sect. 4.1, its u3) is open loop, a schedule of
  steps ``[{torque: N m, start: s, stop: s}]`` (the paper's 20 and 50 N m tests; 50 N m applied
  at 35 s and released at 50 s on the multiple step); the torque of the step active at ``t``
  (start <= t < stop), 0 N m outside every step.

A non-finite ``hp`` reading leaves the latch as it is (the pump keeps its state; the
diagnostics count the period). Plain floats, no ROS.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from hydro_msgs_py.domain import Measurement

PUMP_MODES = ('hysteresis', 'plant', 'on', 'off')
PUMP_INITIAL = ('first_reading', 'on', 'off')


@dataclass(frozen=True)
class BrakeStep:
    """A constant brake torque (N m, >= 0) over start <= t < stop (s)."""

    torque: float
    start: float
    stop: float = math.inf


class BenchProgram:
    """The pump hysteresis and the brake schedule (see module doc).

    Parameters
    ----------
    on_pressure, off_pressure:
        Pa (gauge): the pump switches on at or below ``on_pressure`` and off at or above
        ``off_pressure`` (Sect. 4.2: 125 and 150 bar).
    mode:
        One of :data:`PUMP_MODES`.
    initial:
        One of :data:`PUMP_INITIAL`: the latch before the first reading.
    brake:
        The brake schedule (non-overlapping steps).
    """

    def __init__(self, on_pressure: float = 125e5, off_pressure: float = 150e5,
                 mode: str = 'hysteresis', initial: str = 'first_reading',
                 brake: tuple[BrakeStep, ...] = ()) -> None:
        if not on_pressure < off_pressure:
            raise ValueError('bench: the on pressure must be below the off pressure')
        if mode not in PUMP_MODES:
            raise ValueError(f'bench: pump mode {mode!r} (known: {", ".join(PUMP_MODES)})')
        if initial not in PUMP_INITIAL:
            raise ValueError(f'bench: initial {initial!r} (known: {", ".join(PUMP_INITIAL)})')
        self.on_pressure = float(on_pressure)
        self.off_pressure = float(off_pressure)
        self.mode = mode
        self.initial = initial
        self.brake = tuple(sorted(brake, key=lambda b: b.start))
        self.reset()

    def reset(self) -> None:
        """Forget the latch (the next reading sets it again) and the counters."""
        self.latch: bool | None = None if self.initial == 'first_reading' else \
            self.initial == 'on'
        self.hp = math.nan
        self.nonfinite = 0
        self.switches = 0
        self.pump_command = 0.0
        self.brake_torque = 0.0

    def pump(self, hp: float) -> float:
        """The pump command for the measured HP pressure ``hp`` (Pa)."""
        self.hp = hp
        if self.mode == 'plant':
            self.pump_command = -1.0
            return -1.0
        if self.mode != 'hysteresis':
            self.pump_command = 1.0 if self.mode == 'on' else 0.0
            return self.pump_command
        if not math.isfinite(hp):
            self.nonfinite += 1
            latch = bool(self.latch)            # no reading yet: off
        else:
            latch = hp < self.off_pressure if self.latch is None else self.latch
            if latch and hp >= self.off_pressure:
                latch = False
            elif not latch and hp <= self.on_pressure:
                latch = True
            if self.latch is not None and latch != self.latch:
                self.switches += 1
            self.latch = latch
        self.pump_command = 1.0 if latch else 0.0
        return self.pump_command

    def brake_at(self, t: float) -> float:
        """The scheduled brake torque at ``t`` (s), N m."""
        torque = 0.0
        if math.isfinite(t):
            for step in self.brake:
                if step.start <= t < step.stop:
                    torque = step.torque
                    break
        self.brake_torque = torque
        return torque

    def update(self, t: float, meas: Measurement) -> tuple[float, float]:
        """(pump command, brake torque) for time ``t``."""
        hp = meas.pressures.get('hp', math.nan)
        return self.pump(float(hp)), self.brake_at(t)

    def diagnostics(self) -> dict[str, float]:
        """The measured HP pressure (Pa), the pump command and latch, its switches, the
        brake torque, the periods with a non-finite pressure."""
        return {'hp_pressure': self.hp, 'pump': self.pump_command,
                'pump_latch': -1.0 if self.latch is None else float(self.latch),
                'pump_switches': float(self.switches), 'brake_torque': self.brake_torque,
                'hp_nonfinite': float(self.nonfinite)}


__all__ = ['BenchProgram', 'BrakeStep', 'PUMP_INITIAL', 'PUMP_MODES']
