"""``python -m vesicle.cli``: the ``vesicle`` command."""

import sys

from vesicle.cli.command import main

sys.exit(main())
