"""Input files read safely: regular files only, size-capped, UTF-8, XML without a DTD.

Every file mpcpush reads as input (a scenario, a sweep spec, a robot profile, its URDF or
MJCF) goes through :func:`read_text`: it is opened without blocking (a FIFO cannot hang the
command), must be a regular file (a directory, a FIFO, a device such as a link to
``/dev/zero`` is refused), at most ``max_bytes`` long (checked on the open file, and at most
that much is read) and valid UTF-8. :func:`parse_xml` parses an XML text with ``defusedxml``,
which refuses any DTD (``<!DOCTYPE``) and so every entity (billion laughs, external entities
reading local files), before MuJoCo or placo see the text. :func:`parse_toml` parses a TOML
text whatever it holds (nesting too deep for the parser, an integer beyond Python's digit
limit are errors like invalid TOML). Each problem is a
:class:`~mpcpush.errors.ScenarioError` ``FIELD=PATH: reason`` (or the ``error`` class given).
"""

from __future__ import annotations

import errno
import os
import stat
import sys
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element, ParseError

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import fromstring

from mpcpush.errors import ScenarioError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - the tomli backport (a dependency on 3.10 only)
    import tomli as tomllib

MAX_TEXT_BYTES = 1_000_000
"""Largest scenario, sweep spec or robot profile [bytes] (the bundled ones are under 4 kB)."""
MAX_MODEL_BYTES = 32_000_000
"""Largest URDF or MJCF text [bytes] (the bundled talos URDF is about 0.2 MB)."""

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def read_text(path: str | os.PathLike[str], field: str, max_bytes: int = MAX_TEXT_BYTES,
              what: str = "file", error: type[ScenarioError] = ScenarioError) -> str:
    """The UTF-8 text of the regular file ``path`` (a BOM dropped); any problem is an ``error``
    naming ``field`` and the path."""
    name = str(path)

    def fail(reason: str) -> ScenarioError:
        return error(field, name, reason)

    if "\0" in name:
        raise fail("a path cannot hold a NUL character")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        if exc.errno == errno.ENOENT:
            raise fail("no such file") from None
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise fail(f"is {_kind(st.st_mode)}, not a {what}")
        if st.st_size > max_bytes:
            raise fail(f"{st.st_size} bytes; a {what} has at most {max_bytes}")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:  # grew while it was read
        raise fail(f"over {max_bytes} bytes; a {what} has at most {max_bytes}")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise fail(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None


def check_regular(path: str | os.PathLike[str], field: str, value: Any,
                  error: type[ScenarioError] = ScenarioError) -> None:
    """An ``error`` naming ``field`` and ``value`` if ``path`` exists and is not a regular file:
    a file another program will read (a mesh, an included model), looked at with ``stat``, never
    opened, so a FIFO or a device cannot block or flood the reader. A missing file is the
    reader's to report."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return
    if not stat.S_ISREG(mode):
        raise error(field, value, f"names {str(path)!r}, which is {_kind(mode)}, not a regular file")


def parse_toml(text: str, field: str, value: Any,
               error: type[ScenarioError] = ScenarioError) -> dict[str, Any]:
    """The table of the TOML ``text``; invalid TOML, nesting deeper than the parser's recursion
    or an integer of more digits than Python converts is an ``error`` naming ``field`` and
    ``value`` (the file): ``not valid TOML: ...``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(field, value, f"not valid TOML: {exc}") from None
    except RecursionError:
        raise error(field, value, "not valid TOML: nested too deeply") from None
    except ValueError as exc:  # an integer beyond sys.get_int_max_str_digits()
        raise error(field, value, f"not valid TOML: {exc}") from None


def parse_xml(text: str, field: str, value: Any, error: type[ScenarioError] = ScenarioError) -> Element:
    """The root element of the XML ``text``; invalid XML, or any DTD or entity declaration, is
    an ``error`` naming ``field`` and ``value`` (the file)."""
    try:
        return fromstring(text, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise error(field, value, f"XML with a DTD or entities is refused ({type(exc).__name__})") from None
    except ParseError as exc:
        raise error(field, value, f"not valid XML: {exc}") from None


def read_xml(path: str | Path, field: str, error: type[ScenarioError] = ScenarioError,
             what: str = "model file") -> str:
    """The text of the XML file ``path`` (:func:`read_text` with :data:`MAX_MODEL_BYTES`),
    checked by :func:`parse_xml`."""
    text = read_text(path, field, MAX_MODEL_BYTES, what, error)
    parse_xml(text, field, str(path), error)
    return text
