"""Sample records (Parquet table + JSON metadata) and the resume journal of a run."""

from .journal import Journal, fingerprint
from .record import RECORD_FORMAT, Record, read_record, record_exists, write_record

__all__ = ["Journal", "fingerprint", "RECORD_FORMAT", "Record", "read_record", "record_exists",
           "write_record"]
