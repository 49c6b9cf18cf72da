"""YAML and JSON documents that a user or a peer hands us (job specs, scenes), read within bounds.

A document is data, so what makes a parser or the code after it explode is refused before it can:
more than MAX_NODES values once YAML aliases are expanded (an alias bomb of a few hundred bytes
expands to billions of nodes for whoever walks the result; aliases themselves are fine, `yaml.dump`
writes them for shared values), nesting deeper than MAX_DEPTH (RecursionError in the parser or in the
validators), and integers longer than MAX_INT_DIGITS (Python refuses to convert 4,300 digits; no
field needs 30).
Each refusal is a DataLimitError with one line saying what and where. A loaded document is a tree:
an alias's value is a copy at each place it is used (PyYAML would share one object), so whoever fills
in one place never changes another, and nobody needs to copy it first. It parses only: no files, no
I/O. The ``*_with_positions`` loaders also answer where a value was written (:class:`Positions`), so
an error can say ``FILE:LINE:COL``; a lookup walks the parsed nodes along one path only, so an alias is
followed, never expanded, and the bounds above still hold. Such documents are then judged by their
JSON Schema in :mod:`.document_schema`.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import yaml

MAX_DEPTH = 64
MAX_INT_DIGITS = 30
MAX_NODES = 1_000_000   # values after alias expansion: far above any real spec or scene, walked in < 1 s


class DataLimitError(ValueError):
    """The document is outside the bounds a job spec or scene may have (one line); ``position``
    says where, when the refusal is about one value (an integer too long)."""

    def __init__(self, message: str, position: "Position | None" = None) -> None:
        super().__init__(message)
        self.position = position


def _bounded_int(text: str) -> int:
    digits = text.lstrip("+-").replace("_", "")
    if len(digits) > MAX_INT_DIGITS:
        raise DataLimitError(f"an integer of {len(digits)} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def _refuse_yaml11_number(loader: Any, node: Any) -> None:
    """YAML 1.1 reads `1:30` as 90 (base 60) and `1_000` as 1000: a job spec or scene that means
    either writes the number itself; one that meant text quotes it. Refused, not guessed."""
    text = str(node.value)
    if ":" in text:
        read = (yaml.SafeLoader.construct_yaml_float if "." in text else yaml.SafeLoader.construct_yaml_int)(loader, node)
        raise DataLimitError(f"{text!r} is a YAML 1.1 base-60 number (it would read as {read}): write the "
                             "number itself, or quote it if it is text", _position(node))
    if "_" in text:
        raise DataLimitError(f"{text!r} has underscores, which YAML 1.1 drops (it would read as "
                             f"{text.replace('_', '')}): write the number without them, or quote it if it is text",
                             _position(node))


class _BoundedLoader(yaml.SafeLoader):
    """safe_load with bounded integers (size and depth are checked on the result), no YAML 1.1
    base-60 or underscored numbers, and no key twice in one mapping."""

    def construct_yaml_int(self, node: Any) -> int:
        _refuse_yaml11_number(self, node)
        digits = str(node.value).lstrip("+-").replace("_", "")
        if len(digits) > MAX_INT_DIGITS:
            raise DataLimitError(f"an integer of {len(digits)} digits (at most {MAX_INT_DIGITS})", _position(node))
        return yaml.SafeLoader.construct_yaml_int(self, node)

    def construct_yaml_float(self, node: Any) -> float:
        _refuse_yaml11_number(self, node)
        return yaml.SafeLoader.construct_yaml_float(self, node)

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue            # a merge key's values are overridden on purpose
            key = (key_node.tag, key_node.value) if isinstance(key_node, yaml.ScalarNode) else None
            if key is None:
                continue            # a collection as a key: PyYAML refuses it itself
            if key in seen:
                raise DataLimitError(_twice(key_node.value), _position(key_node))
            seen.add(key)
        return yaml.constructor.SafeConstructor.construct_mapping(self, node, deep=deep)


def _twice(key: Any) -> str:
    return f"key {key!r} appears twice in one mapping (YAML would keep the last and drop the first): say it once"


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_yaml_int)
_BoundedLoader.add_constructor("tag:yaml.org,2002:float", _BoundedLoader.construct_yaml_float)

# libyaml's parser when PyYAML was built with it (its wheels are): ~5x faster than the pure-Python
# one on a job spec, the same nodes; what becomes a value is the same Python constructor. A
# document it refuses is parsed again by the pure-Python loader, whose error says more ("but got
# '<stream end>'") and is the one users have always seen.
_FastBoundedLoader: Any = None
if hasattr(yaml, "CSafeLoader"):
    class _FastBoundedLoader(yaml.CSafeLoader):  # type: ignore[no-redef]  # the Any above, None without libyaml
        construct_yaml_int = _BoundedLoader.construct_yaml_int
        construct_yaml_float = _BoundedLoader.construct_yaml_float
        construct_mapping = _BoundedLoader.construct_mapping

    _FastBoundedLoader.add_constructor("tag:yaml.org,2002:int", _FastBoundedLoader.construct_yaml_int)
    _FastBoundedLoader.add_constructor("tag:yaml.org,2002:float", _FastBoundedLoader.construct_yaml_float)

# What libyaml's parser asks the Python resolver for every scalar depends on the scalar's text
# alone when no path resolver is registered (SafeLoader registers none), so the answer for a short
# text is kept: a job spec's keys and numbers repeat, and the resolver's regular expressions were a
# sixth of loading one. Bounded: short texts only, and at most _RESOLVED_LIMIT of them.
_RESOLVED: dict[tuple[str, Any], str] = {}
_RESOLVED_LIMIT = 65_536
_RESOLVED_TEXT = 64


def _resolve_scalar(loader: Any, kind: Any, value: Any, implicit: Any) -> Any:
    if kind is not yaml.ScalarNode or len(value) > _RESOLVED_TEXT or loader.yaml_path_resolvers:
        return yaml.resolver.BaseResolver.resolve(loader, kind, value, implicit)
    key = (value, implicit)
    tag = _RESOLVED.get(key)
    if tag is None:
        tag = yaml.resolver.BaseResolver.resolve(loader, kind, value, implicit)
        if len(_RESOLVED) < _RESOLVED_LIMIT:
            _RESOLVED[key] = tag
    return tag


if _FastBoundedLoader is not None:
    _FastBoundedLoader.resolve = _resolve_scalar


class _NotPlain(Exception):
    """A node the plain constructor leaves to PyYAML's (merge keys, explicit tags, recursion)."""


def _plain_int(loader: Any, node: yaml.ScalarNode) -> int:
    # A decimal without a leading zero (`017` is YAML 1.1 octal) is int(); the rest (signs, 0x, 0b,
    # octal, `1_000`, `1:30`, too many digits) goes to the bounded constructor.
    text = node.value
    if text.isascii() and text.isdigit() and (len(text) == 1 or text[0] != "0") and len(text) <= MAX_INT_DIGITS:
        return int(text)
    return _BoundedLoader.construct_yaml_int(loader, node)


def _plain_float(loader: Any, node: yaml.ScalarNode) -> float:
    # float() reads what the YAML 1.1 float pattern matched as SafeLoader does (sign, single
    # underscores between digits, exponent); what it refuses (.inf, .nan, `1:30.5`, `1__0.5`) goes
    # to SafeLoader's constructor.
    try:
        if "_" not in node.value:
            return float(node.value)
    except ValueError:
        pass
    return _BoundedLoader.construct_yaml_float(loader, node)


_PLAIN_SCALARS: dict[str, Any] = {
    "tag:yaml.org,2002:str": lambda loader, node: node.value,
    "tag:yaml.org,2002:int": _plain_int,
    "tag:yaml.org,2002:float": _plain_float,
    "tag:yaml.org,2002:bool": yaml.SafeLoader.construct_yaml_bool,
    "tag:yaml.org,2002:null": lambda loader, node: None,
}
_STR = "tag:yaml.org,2002:str"
_MAP = "tag:yaml.org,2002:map"
_SEQ = "tag:yaml.org,2002:seq"
_SCALAR = yaml.ScalarNode


def _construct_plain(loader: Any, root: yaml.Node) -> Any:
    """The value of a node tree of plain data (strings, numbers, booleans, nulls, lists, mappings
    with scalar keys), built as SafeLoader builds it, by the same scalar constructors, without its
    generator machinery: a third of loading a job spec. Anything else raises _NotPlain, and
    PyYAML's constructor builds the document (and says what is wrong with it).

    The bounds are kept while building, so nothing walks the result again: an alias is built again
    where it is used (a copy, which is what the bound counts anyway), so the result is a tree and no
    container is reached twice; a recursive alias meets the depth bound, as check_depth refuses it."""
    remaining = MAX_NODES - 1      # the root; each container counts its items, keys aside as check_depth does
    scalars = _PLAIN_SCALARS

    def scalar(node: yaml.Node) -> Any:   # a ScalarNode (the caller tests its class, a narrowing mypy cannot see)
        make = scalars.get(node.tag)
        if make is None:
            raise _NotPlain(node.tag)
        return make(loader, node)

    def value(node: yaml.Node, depth: int) -> Any:
        # Text, the commonest value and key, is taken in the loops below without a call.
        nonlocal remaining
        kind = node.__class__
        if kind is _SCALAR:
            return scalar(node)
        if depth > MAX_DEPTH:
            raise DataLimitError(f"nested more than {MAX_DEPTH} levels deep")
        items = node.value
        remaining -= len(items)
        if remaining < 0:
            raise DataLimitError(f"more than {MAX_NODES} values once YAML aliases are expanded")
        if kind is yaml.SequenceNode and node.tag == _SEQ:
            return [item.value if item.__class__ is _SCALAR and item.tag == _STR else value(item, depth + 1)
                    for item in items]
        if kind is yaml.MappingNode and node.tag == _MAP:
            out = {}
            for key_node, value_node in items:
                if key_node.__class__ is not _SCALAR or key_node.tag not in scalars:
                    raise _NotPlain("a key that is not a plain scalar (or a merge key)")
                key = key_node.value if key_node.tag == _STR else scalar(key_node)
                if key in out:
                    raise DataLimitError(_twice(key), _position(key_node))
                if value_node.__class__ is _SCALAR and value_node.tag == _STR:
                    out[key] = value_node.value
                else:
                    out[key] = value(value_node, depth + 1)
            return out
        raise _NotPlain(node.tag)

    return value(root, 1)


def plain_copy(value: Any) -> Any:
    """A copy of a document's lists and dicts (every other value of plain data is immutable): a
    tree, in which no container is reached twice. Only for documents check_depth accepted, so the
    recursion stays within MAX_DEPTH and the copies of aliases within MAX_NODES."""
    if isinstance(value, dict):
        return {k: plain_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [plain_copy(v) for v in value]
    return value


def check_depth(doc: Any, limit: int = MAX_DEPTH, max_nodes: int = MAX_NODES) -> None:
    """Refuse containers nested deeper than ``limit``, or more than ``max_nodes`` values counting
    every alias as the copy a reader walks (iteratively: no recursion to exhaust, and it stops at
    the limit instead of walking a bomb to its end)."""
    stack: list[tuple[Any, int]] = [(doc, 1)]
    seen = 0
    while stack:
        value, depth = stack.pop()
        seen += 1
        if seen > max_nodes:
            raise DataLimitError(f"more than {max_nodes} values once YAML aliases are expanded")
        children: Iterable[Any]
        if isinstance(value, dict):
            children = value.values()
        elif isinstance(value, list):
            children = value
        else:
            continue
        if depth > limit:
            raise DataLimitError(f"nested more than {limit} levels deep")
        stack.extend((child, depth + 1) for child in children)


def load_yaml(text: str) -> Any:
    """yaml.safe_load within the bounds, as a tree (see above); YAML syntax errors stay yaml.YAMLError."""
    return load_yaml_with_positions(text)[0]


@dataclass(frozen=True)
class Position:
    """Where a value starts in the document's text, 1-based (what editors and compilers print)."""
    line: int
    column: int


def _position(node: yaml.Node) -> Position:
    return Position(node.start_mark.line + 1, node.start_mark.column + 1)


class Positions:
    """The source position of any value of a parsed document, by its path (keys and list indexes).

    Built on the YAML node tree the loader composed (for JSON: composed from the text on the first
    lookup, as JSON is YAML flow syntax; text YAML cannot read, such as tab indentation, has no
    positions). A path that is not in the text (a missing key) answers its nearest ancestor."""

    def __init__(self, root: yaml.Node | None = None, text: str | None = None) -> None:
        self._root = root
        self._text = text
        # Each mapping's keys, indexed when first looked into: a document with 200,000 problems is
        # placed in linear time, not by scanning its mapping once per problem.
        self._keys: dict[yaml.MappingNode, dict[str, tuple[yaml.Node, yaml.Node]]] = {}

    def _node(self) -> yaml.Node | None:
        if self._root is None and self._text is not None:
            text, self._text = self._text, None
            try:
                # JSON text that load_json accepted (≤ MAX_DEPTH deep, no aliases): libyaml's parser,
                # when installed, is ten times faster than the pure-Python one.
                loader = getattr(yaml, "CSafeLoader", _BoundedLoader)
                self._root = yaml.compose(text, Loader=loader)  # noqa: S506 - composes nodes only, builds nothing
            except (yaml.YAMLError, RecursionError, ValueError):
                self._root = None
        return self._root

    def value(self, path: Sequence[str | int]) -> Position | None:
        """Where the value at ``path`` starts (or its nearest written ancestor)."""
        return self._find(path, key=False)

    def key(self, path: Sequence[str | int]) -> Position | None:
        """Where the key of the value at ``path`` is written (an unknown key is reported there)."""
        return self._find(path, key=True)

    def _find(self, path: Sequence[str | int], key: bool) -> Position | None:
        node = self._node()
        if node is None:
            return None
        found = _position(node)
        for part in path:
            child = key_node = None
            if isinstance(node, yaml.MappingNode):
                index = self._keys.get(node)
                if index is None:
                    # the last of duplicate keys wins, as in the loaded data
                    index = self._keys[node] = {k.value: (k, v) for k, v in node.value
                                                if isinstance(k, yaml.ScalarNode)}
                key_node, child = index.get(str(part), (None, None))
            elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and 0 <= part < len(node.value):
                child = node.value[part]
            if child is None:
                return found
            node = child
            found = _position(key_node if key and key_node is not None else child)
        return found


# libyaml's composer recurses in C: some 30,000 levels deep it overflows the C stack, a crash that
# no RecursionError catches (`[` thirty thousand times, 30 KB). Its parser does not recurse, so a
# text long enough to nest that deep is walked as events first and refused past MAX_DEPTH before
# anything composes it; a shorter one cannot nest deep enough to matter.
_SHALLOW_TEXT_CHARS = 10_000


def _refuse_deep_nesting(text: str) -> None:
    depth = 0
    try:
        for event in yaml.parse(text, Loader=_FastBoundedLoader):
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise DataLimitError(f"nested more than {MAX_DEPTH} levels deep", _mark(event))
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
    except yaml.YAMLError:
        pass          # a syntax error: the loaders below say it, with their fuller message


def _mark(event: Any) -> "Position | None":
    mark = getattr(event, "start_mark", None)
    return Position(mark.line + 1, mark.column + 1) if mark is not None else None


def load_yaml_with_positions(text: str) -> tuple[Any, Positions]:
    """:func:`load_yaml`, and where each value was written."""
    if _FastBoundedLoader is not None:
        if len(text) > _SHALLOW_TEXT_CHARS:
            _refuse_deep_nesting(text)
        try:
            return _load_with(_FastBoundedLoader, text)
        except yaml.YAMLError:
            pass          # the pure-Python loader below raises its own, fuller message
    return _load_with(_BoundedLoader, text)


def _load_with(loader_class: Any, text: str) -> tuple[Any, Positions]:
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        doc = None
        if node is not None:
            try:
                doc = _construct_plain(loader, node)     # within the bounds, and a tree
            except _NotPlain:
                doc = loader.construct_document(node)
                check_depth(doc)
                doc = plain_copy(doc)                   # PyYAML shares an alias's value
    except RecursionError:
        raise DataLimitError(f"nested more than {MAX_DEPTH} levels deep") from None
    finally:
        loader.dispose()
    return doc, Positions(node)


def load_json_with_positions(text: str) -> tuple[Any, Positions]:
    """:func:`load_json`, and where each value was written (worked out only when asked)."""
    return load_json(text), Positions(text=text if isinstance(text, str) else text.decode("utf-8", "replace"))


def load_json(text: str | bytes) -> Any:
    """json.loads within the bounds; JSON syntax errors stay json.JSONDecodeError."""
    try:
        doc = json.loads(text, parse_int=_bounded_int)
    except RecursionError:
        raise DataLimitError(f"nested more than {MAX_DEPTH} levels deep") from None
    check_depth(doc)
    return doc
