"""``python -m lammpsgran.cli``: the ``lammpsgran`` command."""
import sys

from lammpsgran.cli.main import main

if __name__ == "__main__":   # importing it (the API reference does) runs nothing
    sys.exit(main())
