"""The run as stages: :mod:`.build` (config -> objects, checks and estimates), :mod:`.simulate` (a generator of
echo blocks), :mod:`.process` (products) and :mod:`.run` (the thin orchestrator). See docs/architecture.md."""
