"""The studies that write the repository's docs (docs/results*.md and docs/figures): the paper reproduction
(:mod:`studies.results`), the multipath comparison, the mesh ship, the sea clutter and the RAO-source studies.

They live in the source checkout, not in the installed package: run them from the repository root with
``python -m studies.results [--multipath] [--mesh] [--clutter] [--quick] [--overwrite] [--out docs]``. They use
only shipsim's public API and its packaged example scenarios. The benchmarks (``shipsim bench``) stay in the
package, in :mod:`shipsim.studies`.
"""
