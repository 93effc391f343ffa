"""Read a YAML file of dil-app (vehicles, ECU calibration, courses, maneuvers, presets, sweeps).

Every YAML file the app reads goes through :func:`read_yaml`: the guarded open of
:mod:`dil_app.config.text_file` (regular files only, at most 4 MiB, strict UTF-8), the same
loader (YAML 1.2 floats) and the same one-line :class:`~dil_app.errors.ConfigError` for a
missing file or a syntax error, naming the file and the line.

The loader also refuses, with the line, what would otherwise crash or never end:

* nesting deeper than :data:`MAX_DEPTH` levels (PyYAML's composer recurses once a level:
  3000 ``[`` were a RecursionError);
* aliases that expand beyond :data:`MAX_ALIAS_NODES` nodes in all (a "billion laughs"
  file: nine aliases of nine aliases ... are 10^9 strings once expanded, and any error
  message printing the value, or code walking it, never ended), and an alias of a node
  inside itself (a structure that contains itself).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from dil_app.config.text_file import read_text
from dil_app.errors import ConfigError

#: Deepest nesting of lists and mappings accepted [levels]; the shipped files nest at most 6.
MAX_DEPTH = 100
#: Most nodes that aliases may add to a document once expanded [nodes]: ample for reusing a
#: few sections by alias; a billion-laughs file passes it at its third level.
MAX_ALIAS_NODES = 10_000


class _Refused(Exception):
    def __init__(self, mark: Any, message: str):
        super().__init__(message)
        self.mark = mark
        self.message = message


def _expanded_size(node: yaml.Node, sizes: dict[int, int]) -> int:
    """Nodes in a complete ``node`` once every alias in it is expanded (memoised by node identity)."""
    key = id(node)
    if key not in sizes:
        n = 1
        if isinstance(node, yaml.SequenceNode):
            n += sum(_expanded_size(c, sizes) for c in node.value)
        elif isinstance(node, yaml.MappingNode):
            n += sum(_expanded_size(k, sizes) + _expanded_size(v, sizes) for k, v in node.value)
        sizes[key] = n
    return sizes[key]


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``7.89e5`` as a float (YAML 1.2) and refuses deep nesting and alias bombs."""

    def __init__(self, stream: Any):
        super().__init__(stream)
        self._depth = 0
        self._alias_nodes = 0
        self._sizes: dict[int, int] = {}
        self._complete: set[int] = set()  # nodes composed to their end (an alias may refer to them)

    def compose_node(self, parent: Any, index: Any) -> Any:
        """One node, counting nesting depth and the nodes aliases add."""
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            node = super().compose_node(parent, index)
            if id(node) not in self._complete:
                raise _Refused(mark, "an alias inside the node it refers to (a structure inside itself)")
            self._alias_nodes += _expanded_size(node, self._sizes)
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise _Refused(mark, f"aliases expand to over {MAX_ALIAS_NODES} nodes (an alias bomb?)")
            return node
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(self.peek_event().start_mark, f"nested deeper than {MAX_DEPTH} levels")
            node = super().compose_node(parent, index)
            self._complete.add(id(node))
            return node
        finally:
            self._depth -= 1


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def parse_yaml(text: str, file: str) -> Any:
    """Parse YAML text with the app's loader; every problem is one ConfigError naming ``file`` and the line.

    Args:
        text: The document.
        file: Its file's name, for the error.

    Returns:
        The parsed document.

    Raises:
        ConfigError: Not valid YAML, nested too deep, or an alias bomb.
    """
    try:
        loader = _Loader(text)  # its reader refuses unprintable characters (a NUL byte) at once
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        col = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
        code = e.character if isinstance(e.character, int) else ord(e.character)
        raise ConfigError(file, None, f"YAML syntax error: line {line}, column {col}: character #x{code:04x} "
                                      "is not allowed in a YAML file") from None
    except yaml.YAMLError as e:
        raise ConfigError(file, None, f"YAML error: {' '.join(str(e).split())[:200]}") from None
    try:
        node = loader.get_single_node()
        return None if node is None else loader.construct_document(node)
    except _Refused as e:
        where = f"line {e.mark.line + 1}, column {e.mark.column + 1}: " if e.mark else ""
        raise ConfigError(file, None, f"refused: {where}{e.message}") from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ConfigError(file, None, f"YAML syntax error: {where}{e.problem}") from None
    except yaml.YAMLError as e:
        raise ConfigError(file, None, f"YAML error: {' '.join(str(e).split())[:200]}") from None
    except RecursionError:  # a construct the depth cap does not see; never a traceback
        raise ConfigError(file, None, f"refused: nested too deep (over {MAX_DEPTH} levels)") from None
    finally:
        loader.dispose()


def read_yaml_bytes(path: Path) -> tuple[Any, bytes]:
    """Read a YAML file through the guarded open: the parsed document and the bytes it came from.

    Args:
        path: The file.

    Returns:
        ``(document, bytes)``: a mapping, a list, a scalar or None for an empty file; the
        bytes are what was parsed (for the file's hash, without a second read).

    Raises:
        ConfigError: The file is missing, not a regular file, too big, not UTF-8, not
            valid YAML, nested too deep or an alias bomb; one line naming the file.
    """
    text, data = read_text(path)
    return parse_yaml(text, str(path)), data


def read_yaml(path: Path) -> Any:
    """Read a YAML file; every problem is one ConfigError naming the file (and the line).

    Args:
        path: The file.

    Returns:
        The parsed document (a mapping, a list, a scalar or None for an empty file).

    Raises:
        ConfigError: The file is missing, not a regular file, too big, not UTF-8, not
            valid YAML, nested too deep or an alias bomb.
    """
    return read_yaml_bytes(Path(path))[0]
