"""``python -m lammpsgran.scene --markdown | --write README.md | --check README.md``: the
scene schema as the README's markdown block (:func:`lammpsgran.scene.schema.readme.markdown`)."""

from lammpsgran.scene.schema.cli import main

raise SystemExit(main())
