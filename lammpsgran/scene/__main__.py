"""``python -m lammpsgran.scene --markdown | --write FILE | --check FILE``: the
scene schema as the schema page's markdown block (:func:`lammpsgran.scene.schema.readme.markdown`)."""

from lammpsgran.scene.schema.cli import main

if __name__ == "__main__":   # importing it (the API reference does) runs nothing
    raise SystemExit(main())
