"""Shared-memory segments that Fast DDS processes leave behind when they are killed.

Fast DDS (the RMW of the ROS 2 wheels) moves messages between the processes of one host
through segments in ``/dev/shm``: one per participant (``fastrtps_<16 hex digits>``) and one
per listening port (``fastrtps_port<N>``, with a ``sem.fastrtps_port<N>_mutex``). Each has a
lock file beside it (``..._el``, or ``..._sl`` for ports) that its owner holds locked
(``flock``) while it lives. A process that exits normally removes its segments; one killed
with SIGKILL cannot, and its segments stay until someone removes them. This is the rule of
eProsima's own ``fastdds shm clean``: a segment whose lock file nobody holds is a zombie.

:func:`clean_zombie_segments` applies it; the scenarios' node sets call it when one of their
nodes died by a signal, so a killed run leaves no segment behind.
"""
from __future__ import annotations

import fcntl
import os
import re
from pathlib import Path

SHM_DIR = Path('/dev/shm')
_SEGMENT_LOCK = re.compile(r'^(fastrtps|fastdds)_[0-9a-z]{16}_(el|sl)$')
_PORT_LOCK = re.compile(r'^(fastrtps|fastdds)_port\d{1,5}_(el|sl)$')


def _locked(path: Path) -> bool:
    """Whether some live process holds ``path`` locked (a lock we can take: nobody does)."""
    try:
        with open(path, 'ab') as fh:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            fcntl.flock(fh, fcntl.LOCK_UN)
        return False
    except OSError:
        return True


def zombie_segments(shm_dir: Path = SHM_DIR) -> list[Path]:
    """The files of segments whose owner is gone (lock files included)."""
    try:
        names = os.listdir(shm_dir)
    except OSError:
        return []
    out: list[Path] = []
    for name in names:
        lock = shm_dir / name
        if _SEGMENT_LOCK.match(name) and not _locked(lock):
            out += [lock, shm_dir / name[:-3]]
        elif _PORT_LOCK.match(name) and not _locked(lock):
            port = name[:-3]
            out += [lock, shm_dir / port, shm_dir / f'sem.{port}_mutex']
    return out


def clean_zombie_segments(shm_dir: Path = SHM_DIR) -> int:
    """Remove the segments of dead Fast DDS processes; returns how many segments (a
    participant's or a port's) were removed."""
    removed = 0
    for path in zombie_segments(shm_dir):
        try:
            os.remove(path)
            if path.name.endswith(('_el', '_sl')):
                removed += 1
        except FileNotFoundError:
            pass
        except OSError:
            pass
    return removed
