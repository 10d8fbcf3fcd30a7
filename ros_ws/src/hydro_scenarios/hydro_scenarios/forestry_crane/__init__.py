"""The forestry crane's scenarios: one closed-loop run of its node set
(:func:`run_crane`, the generic :func:`hydro_scenarios.runs.run_machine` on this machine)."""
from __future__ import annotations

from pathlib import Path

from hydro_scenarios.runs import run_machine

MACHINE = 'forestry_crane'


def run_crane(args, out: Path, controllers: list[dict], record: bool = True,
              quiet: bool = False, on_progress=None) -> dict:
    """One crane node set (:func:`hydro_scenarios.runs.run_machine`)."""
    return run_machine(args, out, controllers, MACHINE, record=record, quiet=quiet,
                       on_progress=on_progress)


__all__ = ['MACHINE', 'run_crane']
