import sys

from quadjax.bench import main

sys.exit(main())
