"""``python -m shipsim.motion.bem [options]``: the same command as ``shipsim rao [options]`` (a hull's RAO table by
BEM, or the default ship's with ``--default``; see ``shipsim rao --help``)."""

import sys

from ...cli import main

sys.exit(main(["rao", *sys.argv[1:]]))
