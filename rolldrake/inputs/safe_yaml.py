"""Safe reading of the YAML input files (grasps and scenarios).

`load_yaml` refuses, with one line 'FILE: FIELD: problem' (FIELD a YAML path
such as objects[1].position), anything that is not a small UTF-8 text file of
plain YAML data: special files (FIFOs, devices, directories), files over
MAX_BYTES, invalid UTF-8, NUL bytes, duplicate keys, tags other than YAML's
core types (no !!python/...), nesting deeper than MAX_DEPTH, more than
MAX_ALIASES aliases or an expansion of more than MAX_NODES nodes (an alias
bomb is refused on the composed node graph, before anything is expanded),
integers of more than MAX_INT_DIGITS digits. Messages never print a value
longer than a few dozen characters (`brief`) and escape control characters
in file names (`shown`).
"""

from __future__ import annotations

import os
import re
import reprlib
import stat

import yaml

from rolldrake.inputs.errors import InputError
from rolldrake.inputs.paths import PACKAGE_PREFIX, resolve

MAX_BYTES = 1 << 20  # 1 MiB
MAX_DEPTH = 16
MAX_ALIASES = 100
MAX_NODES = 100_000
MAX_INT_DIGITS = 30

_CORE = "tag:yaml.org,2002:"
ALLOWED_TAGS = {_CORE + t for t in ("str", "int", "float", "bool", "null", "map", "seq", "timestamp")}
TOP = "(top level)"
FILE = "(file)"


def shown(path) -> str:
    """A file name printable on one line (control characters escaped)."""
    s = os.fspath(path) if not isinstance(path, str) else path
    if isinstance(s, bytes):
        s = s.decode("utf-8", "backslashreplace")
    if s.isprintable():
        return s
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in s)


_REPR = reprlib.Repr()
_REPR.maxstring = 40
_REPR.maxother = 40
_REPR.maxlist = _REPR.maxdict = _REPR.maxtuple = 4
_REPR.maxlevel = 2


def brief(value) -> str:
    """A short one-line repr of a value for messages."""
    try:
        text = _REPR.repr(value)
    except Exception:  # a broken __repr__ must not hide the real message
        text = f"<{type(value).__name__}>"
    return shown(text)


def clip(text: str, n: int = 80) -> str:
    """One line of at most n characters."""
    text = shown(" ".join(str(text).split()))
    return text if len(text) <= n else text[: n - 3] + "..."


def join(where: str, key) -> str:
    """YAML path of a child: 'a.b', 'a[3]'."""
    if isinstance(key, int):
        return f"{where}[{key}]"
    key = shown(str(key))
    return f"{where}.{key}" if where and where != TOP else key


def read_text(path, error=InputError, limit: int = MAX_BYTES) -> str:
    """The text of a regular file of at most `limit` bytes, strict UTF-8 (a
    UTF-8 byte-order mark is allowed), with no NUL characters. `path` may be a
    package://rolldrake/ URL of a shipped file."""
    name = shown(path)

    def fail(problem):
        raise error(f"{name}: {FILE}: {problem}")

    if isinstance(path, str) and path.startswith(PACKAGE_PREFIX):  # a shipped file, by name
        path = resolve(path)
    try:
        fd = os.open(os.fspath(path), os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except OSError as e:
        fail(f"cannot read file: {e.strerror or type(e).__name__}")
    except (ValueError, TypeError) as e:  # a NUL in the name
        fail(f"cannot read file: {e}")
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            fail("is a directory, not a file")
        if not stat.S_ISREG(st.st_mode):
            kind = (
                "a FIFO"
                if stat.S_ISFIFO(st.st_mode)
                else "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket"
                if stat.S_ISSOCK(st.st_mode)
                else "special"
            )
            fail(f"is {kind}, not a regular file")
        if st.st_size > limit:
            fail(f"is {st.st_size} bytes, more than the limit of {limit} bytes")
        chunks, size = [], 0
        while True:
            try:
                chunk = os.read(fd, min(1 << 16, limit + 1 - size))
            except OSError as e:
                fail(f"cannot read file: {e.strerror or type(e).__name__}")
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                fail(f"is more than the limit of {limit} bytes")
    finally:
        os.close(fd)
    raw = b"".join(chunks)
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[: e.start].count(b"\n") + 1
        fail(f"not UTF-8 text (byte 0x{raw[e.start]:02x} at line {line})")
    if "\x00" in text:
        fail(f"contains a NUL character (line {text[: text.index(chr(0))].count(chr(10)) + 1}); not a text file")
    return text


class _Refused(Exception):
    def __init__(self, where, problem):
        super().__init__(problem)
        self.where, self.problem = where, problem


class _Loader(yaml.SafeLoader):
    """SafeLoader that tracks the YAML path while composing and enforces the limits."""

    def __init__(self, stream):
        super().__init__(stream)
        self.path: list = []
        self.aliases = 0

    def where(self) -> str:
        w = TOP
        for part in self.path:
            w = join("" if w == TOP else w, part) if part is not _KEY else f"{w} (a key)"
        return w

    def compose_node(self, parent, index):
        if isinstance(index, yaml.ScalarNode):
            part = index.value[:40]
        elif isinstance(index, int) and not isinstance(index, bool):
            part = index
        elif parent is not None:
            part = _KEY
        else:
            part = None
        if part is not None:
            self.path.append(part)
        try:
            if self.check_event(yaml.AliasEvent):
                self.aliases += 1
                if self.aliases > MAX_ALIASES:
                    raise _Refused(self.where(), f"more than {MAX_ALIASES} YAML aliases")
                return super().compose_node(parent, index)
            if len(self.path) > MAX_DEPTH:
                raise _Refused(self.where(), f"nested more than {MAX_DEPTH} levels deep")
            node = super().compose_node(parent, index)
            self._check(node)
        except (yaml.YAMLError, RecursionError) as e:
            if not hasattr(e, "yaml_path"):
                e.yaml_path = self.where()
            raise
        finally:
            if part is not None:
                self.path.pop()
        return node

    def _check(self, node):
        if node.tag not in ALLOWED_TAGS:
            tag = node.tag.replace(_CORE, "!!")
            raise _Refused(self.where(), f"YAML tag {brief(tag)} is not allowed (plain data only)")
        if node.tag == _CORE + "int" and len(node.value) > MAX_INT_DIGITS:
            raise _Refused(self.where(), f"integer of {len(node.value)} digits (at most {MAX_INT_DIGITS})")
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key, _ in node.value:
                if not isinstance(key, yaml.ScalarNode):
                    raise _Refused(self.where(), "a mapping key must be a plain scalar")
                ident = (key.tag, key.value)
                if ident in seen:
                    raise _Refused(join("" if self.where() == TOP else self.where(), key.value[:40]), "duplicate key")
                seen.add(ident)


_KEY = object()


def _expanded_size(root) -> int:
    """Nodes of the document with every alias expanded, counted on the
    composed graph (memoized, so a bomb costs its compact size); a recursive
    alias counts as too many."""
    memo, active = {}, set()

    def size(node):
        key = id(node)
        if key in memo:
            return memo[key]
        if key in active:
            return MAX_NODES + 1
        active.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            for child in node.value:
                total += size(child)
                if total > MAX_NODES:
                    break
        elif isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                total += size(k) + size(v)
                if total > MAX_NODES:
                    break
        active.discard(key)
        memo[key] = total
        return total

    return size(root)


# YAML 1.2 floats (1e4, 1.0e4: what Drake's own loader reads), which PyYAML's 1.1 rules read as strings
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def parse_yaml(text: str, name: str, error=InputError):
    """Plain data from YAML text, under the limits above."""
    try:
        loader = _Loader(text)  # the reader checks every character here
    except yaml.reader.ReaderError as e:
        pos = e.position if isinstance(e.position, int) else 0
        line = text[:pos].count("\n") + 1
        raise error(f"{name}: {FILE}: control character U+{e.character:04X} at line {line}; not YAML text") from None
    try:
        try:
            root = loader.get_single_node()
        except _Refused as e:
            raise error(f"{name}: {e.where}: {e.problem}") from None
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            at = f"line {mark.line + 1} column {mark.column + 1}" if mark else "somewhere"
            problem = clip(str(getattr(e, "problem", None) or type(e).__name__))
            raise error(f"{name}: {getattr(e, 'yaml_path', TOP)}: invalid YAML at {at} ({problem})") from None
        except RecursionError as e:
            raise error(f"{name}: {getattr(e, 'yaml_path', TOP)}: nested too deeply") from None
        if root is None:
            return None
        if _expanded_size(root) > MAX_NODES:
            where = TOP
            if isinstance(root, yaml.MappingNode):  # name the field that explodes
                sizes = [(_expanded_size(v), k.value) for k, v in root.value]
                where = shown(max(sizes)[1][:40])
            raise error(f"{name}: {where}: the YAML expands to more than {MAX_NODES} values (aliases of aliases)")
        try:
            return loader.construct_document(root)
        except (yaml.YAMLError, ValueError, OverflowError) as e:
            problem = clip(str(getattr(e, "problem", None) or e))
            raise error(f"{name}: {TOP}: invalid YAML value ({problem})") from None
    finally:
        loader.dispose()


def load_yaml(path, error=InputError, kind: str = "input"):
    """(data, text) of a YAML input file; data is a mapping (an empty, comment-only
    or non-mapping document is refused, naming what it is)."""
    name = shown(path)
    text = read_text(path, error)
    data = parse_yaml(text, name, error)
    if data is None:
        raise error(f"{name}: {TOP}: the file is empty or only comments; expected a mapping of {kind} fields")
    if not isinstance(data, dict):
        what = {list: "a list", str: "plain text"}.get(type(data), f"a {type(data).__name__}")
        raise error(f"{name}: {TOP}: expected a mapping of {kind} fields, got {what} ({brief(data)})")
    return data, text
