"""The Python examples of the project's pages, as the tests run them."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def python_block(page: str, after: str = "") -> str:
    """The first ```python block of ``page`` (relative to the repository) after ``after``."""
    text = (ROOT / page).read_text()
    return re.search(r"```python\n(.*?)```", text.split(after, 1)[1] if after else text,
                     re.S).group(1)


def run_block(page: str, after: str = "") -> dict:
    """Execute :func:`python_block`; its namespace."""
    namespace: dict = {}
    exec(compile(python_block(page, after), str(ROOT / page), "exec"), namespace)
    return namespace
