"""Recognizing a movement's type and setting: offline, and online from a stream of frames."""

from .recognizer import MovementRecognizer, Recognition
from .streaming import Event, StreamingRecognizer

__all__ = ["Event", "MovementRecognizer", "Recognition", "StreamingRecognizer"]
