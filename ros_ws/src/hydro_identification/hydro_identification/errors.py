"""Exceptions of hydro_identification's signal extraction (topic maps, fields, data).

Every error that a user can cause (a bad topic map, a missing topic or field, unusable data)
is one of these, with a message that says what was wrong and what to do, so that command lines
can print ``str(error)`` on one line instead of a traceback. They derive from the recording
errors of :mod:`hydro_recording.errors` (a missing topic is both).
"""
from __future__ import annotations

from hydro_recording.errors import (NotARecordingError, OutputExistsError, RecordingError,
                                    TopicNotFoundError, TruncatedRecordingError,
                                    TruncatedRecordingWarning)


class SignalError(RecordingError):
    """Base class of the errors of reading model signals from a recording (signals.py)."""


class MapError(SignalError):
    """A topic map (which topic and field is which signal) is malformed; names the entry."""


class SignalTopicNotFoundError(TopicNotFoundError, SignalError):
    """A signal's topic is not in the recording (names the signal, topic and what is there)."""

    def __init__(self, signal: str, topic: str, available: list[str] | tuple[str, ...]) -> None:
        super().__init__(topic, available)
        self.signal = signal
        self.args = (f'signal {signal!r}: {self.args[0]}',)


class FieldNotFoundError(SignalError):
    """A signal's field path does not exist in its topic's messages (names the path and the
    message type's fields)."""

    def __init__(self, message: str, *, signal: str = '', topic: str = '', field: str = '',
                 msgtype: str = '', available: list[str] | tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.signal, self.topic, self.field, self.msgtype = signal, topic, field, msgtype
        self.available = list(available)


class SignalDataError(SignalError):
    """A signal's data cannot be used: no finite value, too few samples, no common time span."""


__all__ = ['FieldNotFoundError', 'MapError', 'NotARecordingError', 'OutputExistsError',
           'RecordingError', 'SignalDataError', 'SignalError', 'SignalTopicNotFoundError',
           'TopicNotFoundError', 'TruncatedRecordingError', 'TruncatedRecordingWarning']
