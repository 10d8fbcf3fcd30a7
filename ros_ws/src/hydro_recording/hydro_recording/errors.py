"""Exceptions of the recording I/O (reading bags, recording, inspecting).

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
