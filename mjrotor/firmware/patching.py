"""Apply a unified diff to a source tree, strictly: every hunk's context must match exactly.

A firmware's source is data to mjrotor: it is patched here (no ``patch`` program needed) and
built by its own build system. A hunk whose lines are not found where the diff says (or, if the
file moved, at exactly one other place) is an error naming the file and the hunk: the source is
not the one the patch was written for.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..util.errors import InputError

HUNK = re.compile(r"^@@ -(\d+)(?:,(\d+))? \+(\d+)(?:,(\d+))? @@")


@dataclass
class Hunk:
    old_start: int  # 1-based line of the first old line
    old: list[str] = field(default_factory=list)  # the lines the hunk replaces (context and removed)
    new: list[str] = field(default_factory=list)  # what it puts there (context and added)


@dataclass
class FilePatch:
    path: str  # relative to the tree, the diff's b/ path with one component stripped (patch -p1)
    hunks: list[Hunk] = field(default_factory=list)


def parse(text: str, source: str = "<patch>") -> list[FilePatch]:
    """The file patches of a unified diff (lines before the first ``---`` are a header, ignored)."""
    files: list[FilePatch] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("--- ") and i + 1 < len(lines) and lines[i + 1].startswith("+++ "):
            target = lines[i + 1][4:].split("\t")[0].strip()
            parts = target.split("/", 1)
            if len(parts) != 2 or not parts[1] or ".." in Path(parts[1]).parts or target.startswith("/"):
                raise InputError(f"{source}:{i + 2}: a patched file must be a relative path under the tree, "
                                 f"got {target!r}")
            files.append(FilePatch(parts[1]))
            i += 2
            continue
        m = HUNK.match(line)
        if m:
            if not files:
                raise InputError(f"{source}:{i + 1}: a hunk before any file header")
            old_n = int(m.group(2) or 1)
            new_n = int(m.group(4) or 1)
            hunk = Hunk(int(m.group(1)))
            i += 1
            while i < len(lines) and (len(hunk.old) < old_n or len(hunk.new) < new_n):
                body = lines[i]
                tag, rest = (body[:1], body[1:]) if body else (" ", "")
                if tag == " ":
                    hunk.old.append(rest)
                    hunk.new.append(rest)
                elif tag == "-":
                    hunk.old.append(rest)
                elif tag == "+":
                    hunk.new.append(rest)
                elif tag == "\\":
                    pass  # "\ No newline at end of file"
                else:
                    raise InputError(f"{source}:{i + 1}: unexpected line in a hunk: {body[:40]!r}")
                i += 1
            if len(hunk.old) != old_n or len(hunk.new) != new_n:
                raise InputError(f"{source}: a hunk of {files[-1].path} ends early (line {i})")
            files[-1].hunks.append(hunk)
            continue
        i += 1
    if not files:
        raise InputError(f"{source}: no file patches found")
    return files


def _find(lines: list[str], block: list[str], expected: int) -> int | None:
    """Where ``block`` starts in ``lines``: at ``expected`` (0-based) if it is there, else at its
    only other occurrence; None when it is nowhere or at several places."""
    n = len(block)
    if lines[expected : expected + n] == block:
        return expected
    found = [k for k in range(len(lines) - n + 1) if lines[k : k + n] == block]
    return found[0] if len(found) == 1 else None


def apply(text: str, tree: Path, source: str = "<patch>") -> list[str]:
    """Apply the diff ``text`` to the files under ``tree`` (in place); return the files changed.
    InputError, before any file is written, when a hunk does not apply."""
    results: dict[Path, str] = {}
    for fp in parse(text, source):
        path = tree / fp.path
        if not path.is_file():
            raise InputError(f"{source}: {fp.path} is not in {tree}: the source is not the one the patch is for")
        raw = path.read_text(encoding="utf-8", errors="surrogateescape")
        ending = "\n" if raw.endswith("\n") else ""
        lines = raw.splitlines()
        offset = 0
        for n, hunk in enumerate(fp.hunks, 1):
            at = _find(lines, hunk.old, max(hunk.old_start - 1 + offset, 0))
            if at is None:
                raise InputError(f"{source}: hunk {n} of {fp.path} (line {hunk.old_start}) does not apply: the source "
                                 "is not the one the patch is for")
            lines[at : at + len(hunk.old)] = hunk.new
            offset = at - (hunk.old_start - 1) + len(hunk.new) - len(hunk.old)
        results[path] = "\n".join(lines) + ending
    for path, content in results.items():
        path.write_text(content, encoding="utf-8", errors="surrogateescape")
    return [str(p.relative_to(tree)) for p in results]
