"""`quadjax-evaluate` from a checkout: `python evaluate.py --help` (the program is `quadjax.cli.evaluate`)."""

import sys

from quadjax.cli.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
