"""A fast subset of benchmarks/fuzz.py: every class of mutated input through every command, no traceback."""

import importlib.util
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "fuzz.py"


@pytest.mark.slow
def test_a_fuzz_subset_gives_no_traceback_and_no_hang(shared_data, tmp_path):
    spec = importlib.util.spec_from_file_location("fuzz_bench", BENCH)
    fuzz = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_bench"] = fuzz   # the worker processes find run_case by this name
    spec.loader.exec_module(fuzz)
    summary = fuzz.run(cases=320, seed=12345, workers=2, timeout=120, root=tmp_path)
    assert summary["cases"] == 320 and set(summary["per_class"]) == set(fuzz.CLASSES)
    assert summary["tracebacks"] == 0 and summary["hangs"] == 0, summary["failures"]
    codes = {c for cls in summary["per_class"].values() for c in cls["exit_codes"]}
    assert {"0", "2"} <= codes   # mutated inputs that still work, and ones refused
