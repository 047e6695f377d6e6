import sys

from quadjax.export.writer import main

sys.exit(main())
