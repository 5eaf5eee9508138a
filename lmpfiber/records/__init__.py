"""Sample records (Parquet table + JSON metadata) and the resume journal of a run."""

from .journal import Journal, fingerprint, read_journal, write_journal
from .record import RECORD_FORMAT, Record, plain, read_record, record_exists, write_record

__all__ = ["Journal", "fingerprint", "read_journal", "write_journal", "RECORD_FORMAT", "Record",
           "plain", "read_record", "record_exists", "write_record"]
