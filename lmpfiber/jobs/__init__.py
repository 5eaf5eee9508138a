"""Jobs: one sample assembled from its parts (generate, relax, record)."""

from .metadata import bending_metadata, sample_metadata

__all__ = ["sample_metadata", "bending_metadata"]
