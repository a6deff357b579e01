#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Checks the documentation against the source tree:

1. each first program shown in README.md is byte for byte the committed example file it names;
2. the table rows of the README's "Performance" section are quoted from docs/performance.md, which
   bench/generate_results.py writes;
3. every relative link and image in README.md and docs/**/*.md resolves to a file or folder of the tree, and every
   #fragment to a heading of the page it points at (GitHub's anchor rules).

    tests/docs/check_docs.py [SOURCE_DIR]      (exit 0: all good; 1: each problem printed on its own line)
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

# (example file, fence language): README.md shows each of them whole in a fenced block of that language.
EXAMPLES = [("examples/quickstart.cpp", "cpp"), ("examples/python/first_program.py", "python")]

FENCE = re.compile(r"^ {0,3}(```|~~~)")
INLINE_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_DEF = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
CODE_SPAN = re.compile(r"(`+)(?:.+?)\1")
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")


def prose_lines(text: str):
    """(line number, line) outside fenced code blocks, with code spans blanked."""
    fenced = False
    for number, line in enumerate(text.splitlines(), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            yield number, CODE_SPAN.sub(lambda m: " " * len(m.group(0)), line)


def anchors(text: str) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation other than - and _ dropped, spaces as -, repeats -1, -2."""
    seen: dict[str, int] = {}
    out = set()
    for _, line in prose_lines(text):
        m = HEADING.match(line)
        if not m:
            continue
        title = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", m.group(2))  # a link's text stays, its target goes
        slug = re.sub(r"[^\w\- ]", "", title.replace("`", "").strip().lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def check_examples(root: Path, readme: str) -> list[str]:
    problems = []
    for name, lang in EXAMPLES:
        path = root / name
        if not path.is_file():
            problems.append(f"README.md: shows {name}, which is not in the source tree")
            continue
        block = f"```{lang}\n{path.read_text(encoding='utf-8')}```\n"
        if block not in readme:
            problems.append(f"README.md: its ```{lang} block is not byte-identical to {name} (copy the file into it)")
    return problems


def check_performance_quote(root: Path, readme: str) -> list[str]:
    section = re.search(r"^## Performance\n(.*?)(?=^## )", readme, re.S | re.M)
    if not section:
        return ["README.md: no '## Performance' section"]
    generated = root / "docs" / "performance.md"
    if not generated.is_file():
        return ["README.md: quotes docs/performance.md, which is missing (run bench/generate_results.py)"]
    source = set(generated.read_text(encoding="utf-8").splitlines())
    rows = [line for line in section.group(1).splitlines() if line.startswith("|")]
    return [f"README.md: performance row not in docs/performance.md (copy the summary again): {row[:80]}"
            for row in rows if row not in source]


def check_links(root: Path, page: Path) -> list[str]:
    problems = []
    text = page.read_text(encoding="utf-8")
    rel_page = page.relative_to(root)
    cache: dict[Path, set[str]] = {}
    for number, line in prose_lines(text):
        targets = INLINE_LINK.findall(line)
        m = REFERENCE_DEF.match(line)
        if m:
            targets.append(m.group(1))
        for target in targets:
            if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target) or target.startswith("//"):
                continue  # http:, https:, mailto: … are not part of the tree
            file_part, _, fragment = target.partition("#")
            dest = (page.parent / file_part).resolve() if file_part else page.resolve()
            where = f"{rel_page}:{number}: link '{target}'"
            try:
                dest.relative_to(root.resolve())
            except ValueError:
                problems.append(f"{where} leaves the source tree")
                continue
            if not dest.exists():
                problems.append(f"{where}: {dest.relative_to(root.resolve())} does not exist")
                continue
            if fragment and dest.suffix == ".md":
                if dest not in cache:
                    cache[dest] = anchors(dest.read_text(encoding="utf-8"))
                if fragment.lower() not in cache[dest]:
                    problems.append(f"{where}: no heading with anchor '#{fragment}' in {dest.relative_to(root.resolve())}")
    return problems


def main() -> int:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2]).resolve()
    readme = root / "README.md"
    readme_text = readme.read_text(encoding="utf-8")
    problems = check_examples(root, readme_text) + check_performance_quote(root, readme_text)
    pages = [readme, *sorted((root / "docs").rglob("*.md"))]
    for page in pages:
        problems += check_links(root, page)
    for p in problems:
        print(p)
    print(f"check_docs: {len(pages)} pages, {len(EXAMPLES)} examples, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
