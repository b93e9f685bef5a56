"""The progress bar of the long benchmarks (shared by :mod:`~shipsim.studies.bench` and
:mod:`~shipsim.studies.accuracy`)."""


def steps(total, label):
    """A progress bar with ETA on stderr (tqdm) over ``total`` steps of a long benchmark, when stderr is a
    terminal; else a silent stand-in with the same ``update``/``close``."""
    import sys

    if sys.stderr.isatty():
        from tqdm import tqdm

        return tqdm(total=total, desc=label, file=sys.stderr, dynamic_ncols=True)

    class _Quiet:
        def update(self, n=1):
            pass

        def close(self):
            pass

    return _Quiet()
