"""``lammpsgran scenes [NAME]``: list the built-in scenes, or print one as TOML."""

from __future__ import annotations

from lammpsgran.cli.common import EXIT_OK


def cmd(args) -> int:
    from lammpsgran.scene.model import builtin_names, builtin_text, load_scene
    if args.name:
        print(builtin_text(args.name), end="")
        return EXIT_OK
    for name in builtin_names():
        print(f"{name:10s} {load_scene(name).description}")
    return EXIT_OK


def register(sub) -> None:
    q = sub.add_parser("scenes", help="list built-in scenes, or print one's TOML")
    q.add_argument("name", nargs="?")
    q.set_defaults(func=cmd)
