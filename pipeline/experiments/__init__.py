"""Experiments: one scenario kind each, from a validated scenario to its result and run folder.

- :mod:`pipeline.experiments.gust` — the TR-89 gust run (atmosphere → flight → instruments →
  reconstruction → analysis), :func:`~pipeline.experiments.gust.run_scenario`.
- :mod:`pipeline.experiments.engine` — the TR-238 engine experiment (``experiment: engine``),
  with its plant registry :mod:`~pipeline.experiments.engine_plants` and TR-238's findings and
  controls :mod:`~pipeline.experiments.tr238`.
- :mod:`pipeline.experiments.study` — the TR-89 study over a folder of gust scenarios.

Experiments use the stages, writers and plants below them; nothing below imports an experiment.
"""
