"""Whether a change to vision leaves what it finds on the real scans exactly as it was: a digest per folder.

    .venv/bin/python benchmarks/vision_digest.py --save bench-out/digest/before.json    # on the code before
    .venv/bin/python benchmarks/vision_digest.py --compare bench-out/digest/before.json  # on the code after

Every folder of `benchmarks/solve.py --part real` (with its `--back`), and the first six sheets of the
synthetic 1000 pieces (`benchmarks/profile_vision.py`'s, made once in bench-out/profile/), go through
`jigsolve.inspect` on two workers. Each folder's pieces (source, corners, outline, scale, each side's kind,
points, arclength and colours), its rejected blobs and its warnings are hashed. The same digest means the same
pieces to the last bit, so `--part real` needs no new run for a vision change that keeps every digest (under
2 minutes here, against 25 for the solves). `--compare` names the folders whose digest changed, with their
pieces and rejected blobs before and after. Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from profile_vision import sources   # this folder is on the path
from solve import DATA, REAL


def _update(h, array) -> None:
    h.update(np.ascontiguousarray(np.asarray(array, float)).tobytes())


def digest(vision) -> str:
    """A hash of a vision result's pieces, rejected blobs and warnings."""
    h = hashlib.blake2b(digest_size=12)
    for p in vision.solution.pieces:
        h.update(repr((p.source, p.kind, p.scale)).encode())
        for a in (p.corners, p.centroid, p.outline if p.outline is not None else ()):
            _update(h, a)
        for s in p.sides:
            h.update(s.kind.encode())
            for a in (s.points, [s.arclength or 0.0], s.colours):
                if a is not None:
                    _update(h, a)
    for r in vision.solution.rejected:
        h.update(repr(sorted(r.items())).encode())
    h.update(repr(vision.warnings).encode())
    return h.hexdigest()


def cases() -> list[tuple[str, list[str], bool]]:
    """(name, inputs, back) of every real folder and of the synthetic sheets."""
    if not DATA.is_dir():
        sys.exit(f"benchmarks: the real scans folder {DATA} is missing")
    out = [(name, [str(DATA / name)], "--back" in extra) for name, (extra, _, _) in REAL.items()]
    return out + [("synthetic-1000, sheets 1-6", sources("synthetic-1000")[:6], False)]


def main() -> None:
    import jigsolve

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", type=Path, help="write the digests to this JSON file")
    group.add_argument("--compare", type=Path, help="compare with the digests in this JSON file")
    args = ap.parse_args()
    before = json.loads(args.compare.read_text()) if args.compare else None
    now, changed = {}, []
    for name, inputs, back in cases():
        t = time.perf_counter()
        v = jigsolve.inspect(inputs, back=back, workers=2)
        now[name] = {"pieces": len(v.solution.pieces), "rejected": len(v.solution.rejected), "digest": digest(v)}
        if before is not None and before.get(name) != now[name]:
            changed.append(name)
        same = "" if before is None else " CHANGED" if changed[-1:] == [name] else " same"
        print(f"{name}: {now[name]['pieces']} pieces, {now[name]['rejected']} rejected{same} "
              f"({time.perf_counter() - t:.1f} s)", flush=True)
    if args.save:
        args.save.parent.mkdir(parents=True, exist_ok=True)
        args.save.write_text(json.dumps(now, indent=1))
    else:
        for name in changed:
            print(f"changed: {name}: {before.get(name)} -> {now[name]}")
        print(f"{len(now) - len(changed)} of {len(now)} the same")
    print(json.dumps({"benchmark": "vision_digest", "folders": now, "changed": changed if before else None}))


if __name__ == "__main__":
    main()
