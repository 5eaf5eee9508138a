"""Jobs: one sample assembled from its parts (generate, relax, record)."""

from .metadata import bending_metadata, job_provenance, option_defaults, sample_metadata
from .sample import SampleJob, SampleResult

__all__ = ["SampleJob", "SampleResult", "sample_metadata", "bending_metadata",
           "job_provenance", "option_defaults"]
