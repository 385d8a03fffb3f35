import sys

from flightfaux.cli import main

sys.exit(main())
