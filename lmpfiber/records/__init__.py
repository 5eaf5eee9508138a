"""Sample records (Parquet table + JSON metadata), the resume journal of a run, and the tidy
table of many records (:func:`load_records`)."""

from .catalog import (finished_records, load, load_records, record_folders, refresh, tidy_frame,
                      tidy_table)
from .journal import Journal, fingerprint, read_journal, write_journal
from .record import RECORD_FORMAT, Record, plain, read_record, record_exists, write_record

__all__ = ["Journal", "fingerprint", "read_journal", "write_journal", "RECORD_FORMAT", "Record",
           "plain", "read_record", "record_exists", "write_record", "load_records", "load",
           "tidy_table", "finished_records", "record_folders", "refresh", "tidy_frame"]
