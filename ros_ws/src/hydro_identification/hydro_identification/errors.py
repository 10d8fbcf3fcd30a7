"""Exceptions of hydro_identification's recording I/O (reading bags, recording, inspecting).

Every error that a user can cause (wrong path, wrong topic, damaged file, existing output
directory) is one of these, with a message that says what was wrong and what to do, so that
command lines can print ``str(error)`` on one line instead of a traceback.
"""
from __future__ import annotations


class RecordingError(Exception):
    """Base class of all recording I/O errors of this package."""


class NotARecordingError(RecordingError):
    """The path is neither a rosbag2 directory (``metadata.yaml`` + MCAP) nor an MCAP file."""


class TopicNotFoundError(RecordingError):
    """A topic was asked for that the recording does not hold."""

    def __init__(self, topic: str, available: list[str] | tuple[str, ...]) -> None:
        self.topic = topic
        self.available = list(available)
        shown = ', '.join(self.available) if self.available else '(none)'
        super().__init__(f'topic {topic!r} is not in the recording; it has: {shown}')


class TruncatedRecordingError(RecordingError):
    """The file ends early or is corrupt; ``readable_messages`` could be read before that."""

    def __init__(self, message: str, readable_messages: int = 0) -> None:
        self.readable_messages = readable_messages
        super().__init__(message)


class TruncatedRecordingWarning(UserWarning):
    """Issued when a truncated recording is opened: only part of it can be read."""


class OutputExistsError(RecordingError):
    """The recorder's output directory exists and is not empty (nothing is overwritten)."""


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
