"""Model files: versioned, pickle-free archives of trained models."""

from .model_files import FORMAT, FORMAT_VERSION, load, load_features, save

__all__ = ["FORMAT", "FORMAT_VERSION", "load", "load_features", "save"]
