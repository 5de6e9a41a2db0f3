import sys

from lammpsgran.cli.main import main

sys.exit(main())
