import sys

from asyncevo.cli import main

sys.exit(main())
