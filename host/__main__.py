"""Allow ``python -m host`` as well as the ``host`` console script."""

import sys

from host.cli import main

sys.exit(main())
