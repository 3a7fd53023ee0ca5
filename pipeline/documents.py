"""gustpipe's YAML files — gust scenarios, engine scenarios, sweep files: one bounded reader.

Every file kind is read by :func:`read_yaml` and validated strictly by :func:`strict_validate`:

- a file is at most :data:`MAX_FILE_BYTES` (1 MiB) of UTF-8 text, one YAML document;
- anchors and aliases are allowed, but the document may hold at most :data:`MAX_VALUES` values
  with every alias expanded and nest at most :data:`MAX_DEPTH` levels, so an alias bomb
  ("billion laughs") is refused from its node graph, before anything is expanded; a recursive
  alias is refused;
- a key given twice in one mapping is refused, naming the key's path and both lines (a ``<<``
  merge key may still be overridden, as YAML intends);
- only JSON's types exist: timestamps stay strings, ``!!binary``, ``!!set`` and other tags are
  refused;
- validation is strict: a boolean is not a number, a number is not a string, ``3.5`` is not a
  whole number, and NaN and infinities are refused (``must be a finite number``).

:func:`document_kind` tells the kinds apart (see ``docs/scenario.md``): a mapping with an
``experiment`` key is that experiment's scenario; otherwise one with any of the sweep keys
``base``, ``base_file``, ``axes``, ``cases`` is a sweep file; otherwise a gust scenario.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

#: Largest file any gustpipe YAML reader accepts [bytes].
MAX_FILE_BYTES = 1 << 20
#: Most values (scalars, lists, mappings) a document may hold with its aliases expanded [-].
MAX_VALUES = 100_000
#: Deepest nesting of lists and mappings in a document, aliases expanded [-].
MAX_DEPTH = 32
#: Top-level keys that make a document without ``experiment`` a sweep file.
SWEEP_KEYS = ("base", "base_file", "axes", "cases")
#: The top-level key that makes a document without ``experiment`` a study's negative controls
#: (``scenarios/tr89_controls/controls.yaml``, run by ``gustpipe study FOLDER --controls DIR``).
CONTROLS_KEY = "controls_of"

_MERGE_TAG = "tag:yaml.org,2002:merge"
# tags whose values are not JSON's: refused (their constructors are removed below)
_NON_JSON_TAGS = ("timestamp", "binary", "set", "omap", "pairs")


class DocumentError(ValueError):
    """A YAML file that cannot be read; ``problems`` holds one line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


class _Limit(Exception):
    """A limit of the reader was hit while composing (carries the message)."""


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with JSON's types only and a cap on composed nodes and depth."""

    yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in resolvers if not tag.endswith(":timestamp")]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    yaml_constructors = {
        tag: constructor
        for tag, constructor in yaml.SafeLoader.yaml_constructors.items()
        if tag is None or tag.rsplit(":", 1)[-1] not in _NON_JSON_TAGS
    }

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _Limit(f"line {mark.line + 1}: nested deeper than {MAX_DEPTH} levels")
            self._nodes += 1
            if self._nodes > MAX_VALUES:
                mark = self.peek_event().start_mark
                raise _Limit(f"line {mark.line + 1}: more than {MAX_VALUES} values")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _key_text(node: yaml.Node) -> str:
    return str(node.value) if isinstance(node, yaml.ScalarNode) else "(complex key)"


def path_part(part: Any) -> str:
    """One key of a field path as messages spell it: plain names as they are, others quoted
    (so that a key holding a newline or a dot cannot break the one-line message).

    Parameters
    ----------
    part : object
        A mapping key or list index of the document.
    """
    text = str(part)
    return text if re.fullmatch(r"[A-Za-z0-9_]+", text) else repr(text)


def _join(path: str, part: str | int) -> str:
    if isinstance(part, int):
        return f"{path}[{part}]"
    return f"{path}.{path_part(part)}" if path else path_part(part)


def _check_graph(root: yaml.Node) -> None:
    """Refuse recursive aliases, duplicate keys, and documents too big or deep once expanded.

    Works on the composed node graph, where an alias is a second reference to one node, so the
    expanded size is counted (memoised per node) without expanding anything.
    """
    sizes: dict[int, tuple[int, int]] = {}  # id(node) -> (values, depth), expanded
    on_path: set[int] = set()
    # iterative post-order walk: (node, path, children pushed?)
    stack: list[tuple[yaml.Node, str, bool]] = [(root, "", False)]
    while stack:
        node, path, expanded = stack.pop()
        key = id(node)
        if expanded:
            on_path.discard(key)
            children = _children(node)
            values = 1 + sum(sizes[id(c)][0] for c in children)
            depth = 1 + max((sizes[id(c)][1] for c in children), default=0)
            if values > MAX_VALUES:
                raise _Limit(
                    f"{path or '(document)'}: more than {MAX_VALUES} values with its aliases "
                    f"expanded (line {node.start_mark.line + 1})"
                )
            if depth > MAX_DEPTH:
                raise _Limit(
                    f"{path or '(document)'}: nested deeper than {MAX_DEPTH} levels with its "
                    f"aliases expanded (line {node.start_mark.line + 1})"
                )
            sizes[key] = (values, depth)
            continue
        if key in sizes:
            continue
        if key in on_path:
            raise _Limit(
                f"{path or '(document)'}: recursive alias (line {node.start_mark.line + 1})"
            )
        on_path.add(key)
        stack.append((node, path, True))
        if isinstance(node, yaml.MappingNode):
            _check_duplicate_keys(node, path)
            for key_node, value_node in node.value:
                stack.append((key_node, path, False))
                child = path if key_node.tag == _MERGE_TAG else _join(path, _key_text(key_node))
                stack.append((value_node, child, False))
        elif isinstance(node, yaml.SequenceNode):
            for index, item in enumerate(node.value):
                stack.append((item, _join(path, index), False))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _check_duplicate_keys(node: yaml.MappingNode, path: str) -> None:
    first_line: dict[tuple[str, str], int] = {}
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == _MERGE_TAG:
            continue
        identity = (key_node.tag, key_node.value)
        line = key_node.start_mark.line + 1
        if identity in first_line:
            raise _Limit(
                f"{_join(path, key_node.value)}: duplicate key at line {line} "
                f"(first at line {first_line[identity]}); give each key once"
            )
        first_line[identity] = line


def parse_yaml(text: str) -> Any:
    """Parse one YAML document under the reader's limits (see the module docstring).

    Parameters
    ----------
    text : str
        The document.

    Returns
    -------
    object
        The data (mappings, lists, strings, numbers, booleans, None); None for an empty text.

    Raises
    ------
    DocumentError
        One line: the problem, with its line (and column) or field path.
    """
    loader = None
    try:
        loader = _BoundedLoader(text)  # the reader checks the characters here
        node = loader.get_single_node()
        if node is None:
            return None
        _check_graph(node)
        return loader.construct_document(node)
    except _Limit as exc:
        raise DocumentError([str(exc)]) from None
    except yaml.reader.ReaderError as exc:
        raise DocumentError(
            [f"bad YAML: character #x{exc.character:04x} at offset {exc.position} is not allowed"]
        ) from None
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        where = f" at line {mark.line + 1}" if mark else ""
        problem = exc.problem or "cannot build the value"
        if "constructor for the tag" in problem:
            problem = f"{problem} (gustpipe files hold strings, numbers, booleans, lists, mappings)"
        raise DocumentError([f"bad YAML{where}: {' '.join(problem.split())}"]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = " ".join(str(getattr(exc, "problem", None) or "invalid YAML").split())
        raise DocumentError([f"bad YAML{where}: {problem}"]) from None
    except RecursionError:  # a deep flow collection the depth cap did not see (defensive)
        raise DocumentError([f"nested deeper than {MAX_DEPTH} levels"]) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml(path: str | Path, what: str = "file") -> Any:
    """Read a gustpipe YAML file: size-limited, one document, the reader's limits.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        What the file should be, for messages (``"scenario file"``, ``"sweep file"``).

    Returns
    -------
    object
        The parsed document.

    Raises
    ------
    DocumentError
        One line naming the file: missing, a directory, too large, not UTF-8, empty, bad YAML,
        a reader limit.
    """
    path = Path(path)
    if not path.exists():
        raise DocumentError([f"{path}: no such file"])
    if path.is_dir():
        raise DocumentError([f"{path}: is a directory, not a {what}"])
    try:
        with open(path, "rb") as stream:
            raw = stream.read(MAX_FILE_BYTES + 1)  # never more: a huge file costs nothing
    except OSError as exc:
        raise DocumentError(
            [f"{path}: cannot read ({exc.strerror or type(exc).__name__})"]
        ) from None
    if len(raw) > MAX_FILE_BYTES:
        raise DocumentError(
            [
                f"{path}: larger than {MAX_FILE_BYTES // (1 << 20)} MiB, the limit of a gustpipe {what}"
            ]
        )
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DocumentError(
            [f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})"]
        ) from None
    if not text.strip():
        raise DocumentError([f"{path}: file is empty"])
    try:
        data = parse_yaml(text)
    except DocumentError as exc:
        raise DocumentError([f"{path}: {p}" for p in exc.problems]) from None
    if data is None:
        raise DocumentError([f"{path}: file is empty"])
    return data


def document_kind(data: Any) -> str | None:
    """What a parsed document is: its ``experiment`` value, ``"sweep"`` or ``"gust"``.

    Parameters
    ----------
    data : object
        A parsed YAML document.

    Returns
    -------
    str or None
        ``str(data["experiment"])`` when the key is present; ``"sweep"`` when any of
        :data:`SWEEP_KEYS` is; ``"controls"`` when :data:`CONTROLS_KEY` is; else ``"gust"``;
        None for a document that is not a mapping.
    """
    if not isinstance(data, Mapping):
        return None
    if "experiment" in data:
        return str(data["experiment"])
    if any(key in data for key in SWEEP_KEYS):
        return "sweep"
    if CONTROLS_KEY in data:
        return "controls"
    return "gust"


def non_finite_problems(data: Any, path: str = "") -> list[str]:
    """One line per NaN or infinite number in a document, naming its path.

    Parameters
    ----------
    data : object
        Parsed YAML data.
    path : str
        Path of ``data`` in the document (for the messages).
    """
    if isinstance(data, float) and not math.isfinite(data):
        return [f"{path or '(document)'}: must be a finite number, got {data}"]
    if isinstance(data, Mapping):
        return [p for k, v in data.items() for p in non_finite_problems(v, _join(path, str(k)))]
    if isinstance(data, list | tuple):
        return [p for i, v in enumerate(data) for p in non_finite_problems(v, _join(path, i))]
    return []


def as_written(value: Any) -> str:
    """A value as a YAML file spells it, for messages: ``true``, ``null``, ``'text'``, ``1.5``.

    Parameters
    ----------
    value : object
        A parsed YAML value.
    """
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    return repr(value)


def _plain(value: Any) -> Any:
    if hasattr(value, "tolist"):  # numpy scalars and arrays given through the Python API
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"a {type(value).__name__} is not a YAML value")


def strict_validate(model, data: Any, context: dict | None = None):
    """Validate data against a pydantic model in strict mode, with JSON's types.

    A boolean is not a number, a number is not a string, a float is not a whole number; lists
    stand for tuples (as in YAML). NaN and infinities are refused before validation.

    Parameters
    ----------
    model : type of pydantic.BaseModel
        The document's model.
    data : object
        Parsed YAML data (a mapping for any valid document).
    context : dict, optional
        Handed to the model's validators (pydantic's validation context) [-].

    Returns
    -------
    pydantic.BaseModel
        The validated model.

    Raises
    ------
    DocumentError
        Non-finite numbers, or values that are not YAML's (one line each, naming the path).
    pydantic.ValidationError
        Everything else (the caller words it).
    """
    problems = non_finite_problems(data)
    if problems:
        raise DocumentError(problems)
    try:
        text = json.dumps(data, default=_plain)
    except (TypeError, ValueError) as exc:
        raise DocumentError([f"(document): {exc}"]) from None
    return model.model_validate_json(text, strict=True, context=context)
