"""The layers point one way: robot may use verify, never the reverse; vision does not import the scorer;
the library never imports the command line."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "jigsolve"


def _imports(package: str) -> set[tuple[str, str]]:
    """(file, imported jigsolve module) for every import in ``package``, relative ones resolved."""
    out = set()
    for f in (SRC / package).rglob("*.py") if (SRC / package).is_dir() else [SRC / f"{package}.py"]:
        parts = ["jigsolve", *f.relative_to(SRC).with_suffix("").parts]
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = parts[:len(parts) - node.level] if node.level else []
                mod = ".".join(base + ([node.module] if node.module else []))
                out.add((f.name, mod))
            elif isinstance(node, ast.Import):
                out.update((f.name, a.name) for a in node.names)
    return out


@pytest.mark.parametrize("package, forbidden", [
    ("verify", "jigsolve.robot"), ("vision", "jigsolve.score"), ("vision", "jigsolve.evaluate"),
    ("match", "jigsolve.assemble"), ("vision", "jigsolve.match"), ("model", "jigsolve.vision"),
    *[(p, "jigsolve.cli") for p in ("api", "outputs", "vision", "match", "assemble", "verify", "robot", "synth")],
])
def test_a_layer_does_not_import_what_lies_above_it(package, forbidden):
    bad = sorted(f"{f}: {m}" for f, m in _imports(package) if m == forbidden or m.startswith(forbidden + "."))
    assert not bad, bad
