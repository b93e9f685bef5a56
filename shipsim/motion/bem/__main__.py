"""``python -m shipsim.motion.bem``: solve a hull's RAO table, or the default ship's (``--default``); see
:func:`shipsim.motion.bem.table._main`."""

from .table import _main

_main()
