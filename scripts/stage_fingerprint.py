"""Fingerprints of every stage result of a reduced quarter-car and body-suspension study.

Runs each study from ``doe`` to ``decide`` in a fresh folder and hashes (SHA-256) each
field of what every stage stored: its summary record (without times and run-unique chain
digests), its evaluations and the arrays it wrote under ``artifacts/``. Two versions of
the code whose fingerprints agree give bit-identical stage results; a field that only the
newer version records is listed as added, and is not a difference::

    python scripts/stage_fingerprint.py [--out fingerprints.json] [--check fingerprints.json]

``--check`` compares with a file written by ``--out`` and exits 1 on any difference. Run both
with the same BLAS threads (``OMP_NUM_THREADS=1``): the surrogates' fits are reproducible for a
given thread count, not across thread counts.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from chassisopt.errors import ChassisoptError
from chassisopt.study import Study
from chassisopt.templates import study_template

#: fields of a stage summary that change from run to run without changing the result
VOLATILE = {"seconds", "output", "digest", "html", "files", "problems", "n_timeout"}
#: the fit's table prints its fit times; its numbers are compared through summary and per_output
VOLATILE_OF = {"fit": {"table"}}
STAGES = ("doe", "simulate", "reduce", "fit", "search", "robust", "verify", "decide")
#: the seed's one-shot procedure, whose results must not change: no infill rounds, Sobol candidates only
ONE_SHOT = {"infill": 0, "method": "sample"}


def _hash_value(h: "hashlib._Hash", value: object) -> None:
    h.update(json.dumps(value, sort_keys=True, default=str).encode())


def _hash_arrays(h: "hashlib._Hash", path: Path) -> None:
    with np.load(path) as z:
        for name in sorted(z.files):
            a = np.ascontiguousarray(z[name])
            h.update(name.encode() + str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())


def _timeless(value: object) -> object:
    """*value* without its wall times (``fit_time_s`` of the surrogate tables, ``seconds``)."""
    if isinstance(value, dict):
        return {k: _timeless(v) for k, v in value.items() if k not in ("fit_time_s", "seconds")}
    if isinstance(value, list):
        return [_timeless(v) for v in value]
    return value


def _digest(value: object) -> str:
    h = hashlib.sha256()
    _hash_value(h, value)
    return h.hexdigest()[:16]


def fingerprint(folder: Path) -> dict[str, dict[str, str]]:
    """SHA-256 (16 hex digits) of each field of each stage's stored result in the study *folder*."""
    study = Study.open(folder)
    out: dict[str, dict[str, str]] = {}
    with study.store(readonly=True) as store:
        for name in STAGES:
            st = store.stage(name)
            if st is None:
                out[name] = {"status": "missing"}
                continue
            fields = {"status": _digest(st[0])}
            # messages name the study's (temporary) folder: compare them without it
            fields.update({k: _digest(_timeless(json.loads(json.dumps(v, default=str).replace(str(folder),
                                                                                             "<study>"))))
                           for k, v in st[1].items() if k not in VOLATILE | VOLATILE_OF.get(name, set())})
            h = hashlib.sha256()
            if name == "simulate":
                res = store.table([(c.name, len(c.indexes)) for c in study.model.conditions])
                roles, keys, X, Y, status, message = res
                _hash_value(h, [list(roles), list(keys), list(status), list(message)])
                h.update(np.ascontiguousarray(X).tobytes() + np.ascontiguousarray(Y).tobytes())
            art = study.folder / "artifacts"
            for f in sorted(art.glob(f"{name}*.npz")):
                _hash_arrays(h, f)
            if name == "fit":
                for f in sorted((art / "surrogates").rglob("*")):
                    if f.suffix == ".npz":
                        _hash_arrays(h, f)
                    elif f.suffix == ".json":
                        meta = json.loads(f.read_text())
                        meta.pop("chassisopt_version", None)
                        meta.pop("seconds", None)
                        meta.pop("fit_seconds", None)
                        _hash_value(h, meta)
            fields["arrays"] = h.hexdigest()[:16]
            out[name] = fields
    return out


def _quarter_car(folder: Path) -> Path:
    text = study_template("quarter_car", name="fingerprint-qc", n=64, validation=32, executor="serial",
                          candidates=20_000, verify=16, **ONE_SHOT)
    folder.mkdir(parents=True)
    (folder / "study.toml").write_text(text, encoding="utf-8")
    return folder


def _body_suspension(folder: Path) -> Path:
    from chassisopt.templates import body_suspension_study as study_file

    text = study_file(name="fingerprint-body", n=64, validation=16, executor="serial", candidates=20_000, verify=20,
                      **ONE_SHOT)
    folder.mkdir(parents=True)
    (folder / "study.toml").write_text(text, encoding="utf-8")
    return folder


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the fingerprints to this JSON file")
    parser.add_argument("--check", type=Path, help="compare with fingerprints written by --out")
    parser.add_argument("--studies", nargs="+", default=["quarter_car", "body_suspension"],
                        choices=["quarter_car", "body_suspension"])
    args = parser.parse_args()
    result: dict[str, dict[str, str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.studies:
            folder = {"quarter_car": _quarter_car, "body_suspension": _body_suspension}[name](Path(tmp) / name)
            try:
                Study.open(folder).run(until="decide")
            except ChassisoptError as exc:  # a stage that stops the study is a result too: its message
                print(f"{name}: {exc}")
            result[name] = fingerprint(folder)
            for stage, fields in result[name].items():
                print(f"{name:16s} {stage:9s} {_digest(fields)} ({len(fields)} fields)")
    if args.out:
        args.out.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    if args.check:
        want = json.loads(args.check.read_text())
        different = 0
        for s in want:
            for st, fields in want[s].items():
                got = result.get(s, {}).get(st, {})
                for key, value in fields.items():
                    if got.get(key) != value:
                        different += 1
                        print(f"DIFFERENT: {s} {st}.{key}: {value} -> {got.get(key, 'absent')}")
                added = sorted(set(got) - set(fields))
                if added:
                    print(f"added: {s} {st}: {', '.join(added)}")
        if different:
            return 1
        print("every stage result recorded before is bit-identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
