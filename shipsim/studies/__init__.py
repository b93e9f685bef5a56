"""Studies built on the public API: the paper reproduction (``shipsim results``), the multipath comparison, the
accuracy study and the benchmarks (``shipsim bench``). They read the packaged example scenarios, never the
repository."""
