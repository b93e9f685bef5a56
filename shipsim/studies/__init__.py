"""The benchmarks of ``shipsim bench`` (:mod:`shipsim.studies.bench`; the accuracy study in
:mod:`~shipsim.studies.accuracy`, the clutter cost in :mod:`~shipsim.studies.clutter_bench`). They use only the public
API and read the packaged example scenarios, never the repository. The studies that write the repository's docs
(``docs/results*.md``) are in the checkout's top-level ``studies/`` folder (``python -m studies.results``).
"""
