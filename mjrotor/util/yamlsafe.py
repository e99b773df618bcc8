"""Bounded, safe YAML reading with YAML 1.2 numbers.

Three things PyYAML's ``SafeLoader`` does not do, done here:

* **Numbers as people write them** (the YAML 1.2 core schema): ``1e-6``, ``1E3``, ``-2.5e+4``,
  ``.5``, ``+1.0``, ``1.`` are floats, ``.inf`` / ``-.inf`` / ``.nan`` too; ``12``, ``-3``,
  ``0o17``, ``0x1F`` are integers. PyYAML follows YAML 1.1, where ``1e-6`` (no dot) is a string
  and ``5030_2`` or ``1:30`` are integers; under 1.2 those two are strings. Booleans, null and
  everything else keep SafeLoader's rules. Nothing is executed: a ``!!python/...`` tag is refused.
* **Bounded work**: the text is refused above :data:`MAX_BYTES`; nesting deeper than
  :data:`MAX_DEPTH` is refused while composing (never a ``RecursionError``); the document's size
  with every alias expanded is counted on the node graph (linear in the file) and refused above
  :data:`MAX_NODES`, so a "billion laughs" alias bomb is refused in milliseconds instead of
  being expanded; an integer literal longer than :data:`MAX_INT_DIGITS` digits is refused.
* **Line numbers**: :func:`compose` returns the node graph, from which the caller maps field
  paths to lines.

The limits are module constants; ``MJROTOR_YAML_MAX_BYTES`` / ``MJROTOR_YAML_MAX_NODES`` raise
them for a larger file (read on every call).
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

from .envlimit import env_limit

MAX_BYTES = 8 * 1024 * 1024  # 8 MiB: the largest shipped file is ~10 kB; 10,000 rotors are ~0.7 MB
MAX_DEPTH = 64  # the deepest shipped spec nests 6 levels (grids[i].scenarios[j].params.key[k])
MAX_NODES = 1_000_000  # nodes with aliases expanded; 10,000 explicit rotors are ~100,000
MAX_INT_DIGITS = 400  # beyond this no integer fits a float (1.8e308) nor means anything here

FLOAT_TAG = "tag:yaml.org,2002:float"
INT_TAG = "tag:yaml.org,2002:int"

# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution)
INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
FLOAT_RE = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
NUMBER_FIRST_CHARS = list("-+0123456789.")


class YamlLimitError(yaml.YAMLError):
    """The text is over one of the limits (size, depth, expanded size, integer length)."""

    def __init__(self, problem: str, mark: yaml.Mark | None = None) -> None:
        self.problem = problem
        self.problem_mark = mark
        super().__init__(problem)


def max_bytes() -> int:
    """The size limit in force: ``MJROTOR_YAML_MAX_BYTES`` if set, else :data:`MAX_BYTES`."""
    return env_limit("MJROTOR_YAML_MAX_BYTES", MAX_BYTES)


def max_nodes() -> int:
    """The expanded-size limit in force: ``MJROTOR_YAML_MAX_NODES`` if set, else :data:`MAX_NODES`."""
    return env_limit("MJROTOR_YAML_MAX_NODES", MAX_NODES)


class Resolver12(yaml.resolver.Resolver):
    """SafeLoader's implicit types with YAML 1.2 core-schema integers and floats."""

    yaml_implicit_resolvers: dict = {}  # replaced below: the base resolvers less int/float


Resolver12.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag not in (INT_TAG, FLOAT_TAG)]
    for first, resolvers in yaml.resolver.Resolver.yaml_implicit_resolvers.items()
}
Resolver12.add_implicit_resolver(INT_TAG, INT_RE, NUMBER_FIRST_CHARS)
# after the int rule: the first match wins, and every integer also matches FLOAT_RE
Resolver12.add_implicit_resolver(FLOAT_TAG, FLOAT_RE, NUMBER_FIRST_CHARS)


class Constructor12(yaml.constructor.SafeConstructor):
    """SafeConstructor (plain data only: any other tag is an error) with YAML 1.2 numbers."""

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        text = str(self.construct_scalar(node))
        digits = text.lstrip("+-")
        if len(digits) > MAX_INT_DIGITS:
            raise YamlLimitError(f"refused: an integer of {len(digits)} digits is too large", node.start_mark)
        if digits.startswith(("0o", "0x")):
            value = int(digits[2:], 8 if digits[1] == "o" else 16)
        else:
            value = int(digits, 10)
        return -value if text.startswith("-") else value

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:
        text = str(self.construct_scalar(node))
        low = text.lower()
        if low.endswith(".inf"):
            return -math.inf if low.startswith("-") else math.inf
        if low == ".nan":
            return math.nan
        return float(text)  # never raises: FLOAT_RE only matches what float() reads; 1e999 is inf


Constructor12.add_constructor(INT_TAG, Constructor12.construct_yaml_int)  # type: ignore[type-var]
Constructor12.add_constructor(FLOAT_TAG, Constructor12.construct_yaml_float)  # type: ignore[type-var]


class Loader(
    yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, yaml.composer.Composer, Constructor12, Resolver12
):
    """The pure-Python loader (where PyYAML has no libyaml): a nesting-depth limit while composing."""

    def __init__(self, stream: str) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        Constructor12.__init__(self)
        Resolver12.__init__(self)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise YamlLimitError(f"nested deeper than {MAX_DEPTH} levels", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


if yaml.__with_libyaml__:
    from yaml.cyaml import CParser  # type: ignore[attr-defined]


    class FastLoader(CParser, Constructor12, Resolver12):
        """libyaml's parser and composer (about 10x faster; it refuses nesting over 1000 levels
        itself, and :func:`expanded_size` refuses more than MAX_DEPTH)."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            Constructor12.__init__(self)
            Resolver12.__init__(self)

    COMPOSER: type = FastLoader
else:  # pragma: no cover - PyYAML built without libyaml
    COMPOSER = Loader


def check_size(text: str) -> None:
    limit = max_bytes()
    if len(text) > limit:  # characters; a UTF-8 byte count is never smaller
        raise YamlLimitError(
            f"the text is {len(text):,} characters, over the limit of {limit:,} (MJROTOR_YAML_MAX_BYTES raises it)"
        )


def expanded_size(root: yaml.Node) -> int:
    """Number of nodes of the document with every alias expanded, counted without expanding
    (each distinct node once, memoised): linear in the size of the file. Raises YamlLimitError
    if that is over MAX_NODES or the nesting deeper than MAX_DEPTH."""
    limit = max_nodes()
    sizes: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool, int]] = [(root, False, 1)]
    while stack:
        node, children_done, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise YamlLimitError(f"nested deeper than {MAX_DEPTH} levels", node.start_mark)
        key = id(node)
        if key in sizes:
            continue
        kids: list[yaml.Node]
        if isinstance(node, yaml.MappingNode):
            kids = [n for pair in node.value for n in pair]
        elif isinstance(node, yaml.SequenceNode):
            kids = list(node.value)
        else:
            kids = []
        if not children_done:
            stack.append((node, True, depth))
            stack.extend((k, False, depth + 1) for k in kids if id(k) not in sizes)
            continue
        total = 1 + sum(sizes.get(id(k), 0) for k in kids)
        if total > limit:
            raise YamlLimitError(
                f"the document expands to more than {limit:,} values (aliases '*' repeat what an anchor '&' "
                "names; an alias bomb?); MJROTOR_YAML_MAX_NODES raises the limit",
                node.start_mark,
            )
        sizes[key] = total
    return sizes[id(root)]


def compose(text: str) -> yaml.Node | None:
    """The node graph of one YAML document, within the limits; yaml.YAMLError if it is bad."""
    check_size(text)
    loader = COMPOSER(text)
    try:
        node = loader.get_single_node()
    finally:
        loader.dispose()
    if node is not None:
        expanded_size(node)
    return node


def construct(node: yaml.Node | None) -> Any:
    """The Python data of a composed document (SafeLoader types, YAML 1.2 numbers)."""
    if node is None:
        return None
    loader = Loader("")
    try:
        return loader.construct_document(node)
    finally:
        loader.dispose()
