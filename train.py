"""`quadjax-train` from a checkout: `python train.py --help` (the program is `quadjax.cli.train`)."""

import sys

from quadjax.cli.train import main

if __name__ == "__main__":
    sys.exit(main())
