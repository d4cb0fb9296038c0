"""Design studies: many cases of the existing protocols, on a process pool or a Ray cluster.

* :mod:`footenv.sweep.spec`: the sweep specification (JSON or TOML) and its cases;
* :mod:`footenv.sweep.case`: one case, run through the protocols, as one row;
* :mod:`footenv.sweep.executors`: local process pool, Ray;
* :mod:`footenv.sweep.store`: the results table (CSV or parquet), journalled;
* :mod:`footenv.sweep.run`: resumable runs; :mod:`footenv.sweep.plot`: the figures;
* :mod:`footenv.sweep.bench`: the sweep's benchmark, cases per hour against workers.

Rule: a face over the protocols (and the benchmarks' machine report); no physics of its own.
"""

from .case import evaluate_case, result_columns
from .run import SweepRun, run_sweep
from .spec import Case, SpecError, SweepSpec, expand_cases, load_spec, spec_from_dict
from .store import read_results

__all__ = ["Case", "SpecError", "SweepRun", "SweepSpec", "evaluate_case", "expand_cases", "load_spec",
           "read_results", "result_columns", "run_sweep", "spec_from_dict"]
