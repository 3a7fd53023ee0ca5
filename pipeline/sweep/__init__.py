"""Sweeps: many scenarios from one sweep file, on a local process pool or a Dask cluster.

A sweep file (``docs/sweeps.md``) is a base scenario plus parameter axes (lists, ``{start,
stop, num}`` ranges, ``{seeds: N}``) combined as a full grid (or ``mode: zip``), and/or an
explicit ``cases`` list. :func:`load_sweep` validates and expands it into cases, each a full
scenario with a unique name and a stable content hash. :func:`run_sweep` runs the cases through
any :class:`concurrent.futures.Executor` — in process (one worker), a local process pool, or
``dask.distributed.Client(address).get_executor()`` — and writes the sweep folder::

    <out>/sweep.yaml           the validated sweep file
    <out>/cases/<case>/        one run folder per case (the ``gustpipe run`` contract)
    <out>/ledger.jsonl         one line per finished case: status, error, wall time
    <out>/index.parquet        one row per case: name, hash, parameters, status, numbers
    <out>/figures/<axis>.png   with ``--report``: numbers against each swept axis
    <out>/coverage.csv         with ``--report``, once slope intervals exist

Every run folder is installed atomically; a failed case is recorded and the others go on; a
re-run skips cases whose run folder holds the same scenario hash (resume after a crash or
Ctrl-C). :func:`run_sweep_command` is ``gustpipe sweep``.

Modules: :mod:`~pipeline.sweep.spec` (the sweep file and its expansion into cases),
:mod:`~pipeline.sweep.execute` (one case in a worker, executors), :mod:`~pipeline.sweep.index`
(the index and coverage tables), :mod:`~pipeline.sweep.command` (the run and the command).
This package's namespace is the public face: import from ``pipeline.sweep``.
"""

from pipeline.lazy import public_face

# the public name → its module; imported on first use, so that reading a sweep file (validate)
# does not pay for the executors, the index tables and the plots
_HOMES = {
    "Case": "pipeline.sweep.spec",
    "CaseOutcome": "pipeline.sweep.execute",
    "SerialExecutor": "pipeline.sweep.execute",
    "SweepError": "pipeline.sweep.spec",
    "SweepFile": "pipeline.sweep.spec",
    "SweepPlan": "pipeline.sweep.spec",
    "SweepResult": "pipeline.sweep.command",
    "build_index": "pipeline.sweep.command",
    "check_scenario_path": "pipeline.sweep.spec",
    "coverage_table": "pipeline.sweep.index",
    "execute_case": "pipeline.sweep.execute",
    "expand_axes": "pipeline.sweep.spec",
    "flatten_summary": "pipeline.sweep.index",
    "frf_column": "pipeline.sweep.index",
    "load_sweep": "pipeline.sweep.spec",
    "pick_frf": "pipeline.sweep.index",
    "plan_sweep": "pipeline.sweep.spec",
    "plot_against_axis": "pipeline.sweep.index",
    "run_form": "pipeline.sweep.spec",
    "run_sweep": "pipeline.sweep.command",
    "run_sweep_command": "pipeline.sweep.command",
    "unit_label": "pipeline.sweep.index",
    "unit_of": "pipeline.sweep.index",
    "write_report": "pipeline.sweep.command",
}

__all__ = sorted(_HOMES)


__getattr__, __dir__ = public_face(__name__, _HOMES)
