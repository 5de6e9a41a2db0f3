"""``python -m lammpsgran.scene --markdown | --write FILE | --check FILE``: print the
schema block (docs/reference/scene-schema.md), replace it in a file, or exit 1 if the file's block is stale."""

from __future__ import annotations

from typing import Iterable

from .readme import markdown, readme_block, write_readme


def main(argv: Iterable[str] | None = None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="python -m lammpsgran.scene",
                                 description="The scene schema as markdown for docs/reference/scene-schema.md.")
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--markdown", action="store_true", help="print the markdown block")
    g.add_argument("--write", metavar="FILE", help="replace the block in this file")
    g.add_argument("--check", metavar="FILE", help="exit 1 if the file's block is stale")
    args = ap.parse_args(list(argv) if argv is not None else None)
    if args.markdown:
        print(markdown(), end="")
        return 0
    if args.write:
        print("updated" if write_readme(args.write) else "up to date", args.write)
        return 0
    from pathlib import Path
    ok = readme_block(Path(args.check).read_text()) == markdown()
    print(f"{args.check}: schema block {'up to date' if ok else 'stale: run --write'}")
    return 0 if ok else 1

