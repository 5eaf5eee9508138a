"""Command line: a thin argparse layer over the library."""

from .main import main

__all__ = ["main"]
