"""Every public name has a docstring; the stubs and py.typed ship with the package; the
examples pass mypy --strict (when mypy is installed)."""
from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import incal

REPO = Path(__file__).resolve().parents[2]


def public(obj: object) -> list[tuple[str, object]]:
    return [(n, getattr(obj, n)) for n in getattr(obj, "__all__", [])]


def test_every_public_name_has_a_docstring() -> None:
    missing = []
    for mod in (incal, incal.field):
        for name, obj in public(mod):
            if inspect.ismodule(obj):
                continue
            if not (obj.__doc__ or "").strip():
                missing.append(name)
            if inspect.isclass(obj):
                for m, v in vars(obj).items():
                    if m.startswith("_") and m not in ("__init__",):
                        continue
                    if callable(v) or isinstance(v, property):
                        doc = getattr(v, "__doc__", None)
                        if m != "__init__" and not (doc or "").strip():
                            missing.append(f"{name}.{m}")
    assert missing == []


def test_stubs_ship() -> None:
    pkg = Path(incal.__file__).parent
    assert (pkg / "py.typed").exists()
    assert (pkg / "_incal.pyi").exists()


def test_examples_pass_mypy_strict() -> None:
    pytest.importorskip("mypy")
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--ignore-missing-imports",
         str(REPO / "examples" / "python")],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
