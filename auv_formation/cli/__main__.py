"""``python -m auv_formation.cli``: the same as the ``auv-formation`` command."""

import sys

from auv_formation.cli import main

sys.exit(main(sys.argv[1:]))
