"""Data-only serialization: nested Python values as JSON plus NumPy arrays in one ``.npz``.

:func:`encode` turns a value built of None, bool, int, float (NaN and inf included), str,
list, tuple, dict, numpy scalars and arrays (numeric, bool or str dtypes) and instances of
the dataclasses registered with :func:`data_class` into the bytes of an uncompressed ``.npz``
archive: member ``value`` holds the JSON document (UTF-8), ``a0``, ``a1``, ... the arrays.
:func:`decode` reads it back with ``allow_pickle=False`` and rebuilds only registered
dataclasses from their fields, so decoding never runs code from the file: a crafted archive
is a :class:`~lmpfiber.errors.DataFileError`, not an exploit. Round trips are exact: floats
through their shortest repr, numpy scalars with their dtype, tuples as tuples.

Tags in the JSON (objects of one key starting with ``$``): ``$tuple``, ``$array`` (member
name), ``$np`` ([dtype, value]), ``$data`` ([class name, fields]) and ``$dict`` (key-value
pairs of a dict whose keys are not all plain strings).
"""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile
from typing import Any

import numpy as np

from ..errors import DataFileError, ParameterError

#: Dataclasses that :func:`decode` may rebuild, by name.
DATA_CLASSES: dict[str, type] = {}


def data_class(cls: type) -> type:
    """Class decorator: let :func:`decode` rebuild instances of the dataclass ``cls`` (its
    fields must themselves be encodable)."""
    if not dataclasses.is_dataclass(cls):
        raise ParameterError("cls", f"must be a dataclass, got {cls!r}")
    known = DATA_CLASSES.setdefault(cls.__name__, cls)
    if known is not cls:
        raise ParameterError("cls", f"another data class is registered as {cls.__name__!r}")
    return cls


class _Encoder:
    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}

    def __call__(self, value: Any) -> Any:
        if value is None or isinstance(value, (bool, str)):
            return value
        if isinstance(value, np.generic):
            return {"$np": [value.dtype.str, value.item()]}
        if isinstance(value, (int, float)):
            return value
        if isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise ParameterError("value", "object arrays cannot be stored as data")
            name = f"a{len(self.arrays)}"
            self.arrays[name] = value
            return {"$array": name}
        if isinstance(value, (list, tuple)):
            items = [self(v) for v in value]
            return {"$tuple": items} if isinstance(value, tuple) else items
        if isinstance(value, dict):
            if all(isinstance(k, str) and not k.startswith("$") for k in value):
                return {k: self(v) for k, v in value.items()}
            return {"$dict": [[self(k), self(v)] for k, v in value.items()]}
        if dataclasses.is_dataclass(value) and DATA_CLASSES.get(type(value).__name__) is \
                type(value):
            fields = {f.name: self(getattr(value, f.name)) for f in dataclasses.fields(value)}
            return {"$data": [type(value).__name__, fields]}
        raise ParameterError("value", f"{type(value).__name__} is not storable as data "
                                      "(register a dataclass with data_class)")


def encode(value: Any) -> bytes:
    """The ``.npz`` bytes of ``value`` (module docstring)."""
    encoder = _Encoder()
    text = json.dumps(encoder(value), separators=(",", ":"))
    buffer = io.BytesIO()
    np.savez(buffer, value=np.frombuffer(text.encode("utf-8"), dtype=np.uint8),
             **encoder.arrays)
    return buffer.getvalue()


class _Decoder:
    def __init__(self, archive, where: str):
        self.archive, self.where = archive, where

    def fail(self, message: str) -> DataFileError:
        return DataFileError(message, path=self.where)

    def __call__(self, item: Any) -> Any:
        if isinstance(item, list):
            return [self(v) for v in item]
        if not isinstance(item, dict):
            return item
        if len(item) == 1:
            (tag, body), = item.items()
            if tag.startswith("$"):
                return self.tagged(tag, body)
        return {k: self(v) for k, v in item.items()}

    def tagged(self, tag: str, body: Any) -> Any:
        if tag == "$tuple" and isinstance(body, list):
            return tuple(self(v) for v in body)
        if tag == "$array" and isinstance(body, str) and body in self.archive.files:
            return self.archive[body]
        if tag == "$np" and isinstance(body, list) and len(body) == 2:
            dtype = np.dtype(body[0])
            if dtype.hasobject:
                raise self.fail(f"object scalar {body[0]!r} refused")
            return dtype.type(body[1])
        if tag == "$dict" and isinstance(body, list):
            return {self(k): self(v) for k, v in body}
        if tag == "$data" and isinstance(body, list) and len(body) == 2:
            cls = DATA_CLASSES.get(body[0])
            if cls is None:
                raise self.fail(f"unknown data class {body[0]!r} refused (known: "
                                f"{', '.join(sorted(DATA_CLASSES))})")
            return cls(**{k: self(v) for k, v in body[1].items()})
        raise self.fail(f"malformed {tag} entry")


def decode(data: bytes, where: str = "data") -> Any:
    """The value of :func:`encode`'s bytes; :class:`~lmpfiber.errors.DataFileError` naming
    ``where`` for anything else (no pickles, no classes but the registered ones)."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            document = json.loads(archive["value"].tobytes().decode("utf-8"))
            return _Decoder(archive, where)(document)
    except DataFileError:
        raise
    except (ValueError, KeyError, TypeError, OSError, EOFError, zipfile.BadZipFile,
            UnicodeDecodeError) as exc:
        raise DataFileError(f"not lmpfiber data ({type(exc).__name__}: {exc})",
                            path=where) from None
