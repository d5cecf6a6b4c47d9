"""The package's surface: stubs that match the functions, docstrings, the installed files."""

import ast
import inspect
from pathlib import Path

import pytest

import daf

PUBLIC = ["fit", "evt_params", "roughness", "crossing", "run", "default_config"]


def _stub_functions():
    path = Path(daf.__file__).with_name("__init__.pyi")
    assert path.is_file(), "the stubs are not installed"
    out = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.FunctionDef):
            a = node.args
            positional = [x.arg for x in a.posonlyargs + a.args]
            out.setdefault(node.name, []).append((positional, [x.arg for x in a.kwonlyargs]))
    return out


@pytest.mark.parametrize("name", PUBLIC)
def test_stub_matches_the_function(name):
    stubs = _stub_functions()
    params = inspect.signature(getattr(daf, name)).parameters.values()
    positional = [p.name for p in params if p.kind == p.POSITIONAL_OR_KEYWORD]
    keyword = {p.name for p in params if p.kind == p.KEYWORD_ONLY}
    # Positional parameters in order; an overloaded function's stubs together name every
    # keyword-only one.
    seen = set()
    for pos, kw in stubs[name]:
        assert pos == positional, (name, pos)
        assert set(kw) <= keyword, (name, set(kw) - keyword)
        seen |= set(kw)
    assert seen == keyword, (name, keyword - seen)


@pytest.mark.parametrize("name", PUBLIC + ["FitResult", "Posterior", "Study", "DafError"])
def test_documented(name):
    doc = getattr(daf, name).__doc__
    assert doc and len(doc) > 40, name


def test_typed_marker_installed():
    assert Path(daf.__file__).with_name("py.typed").is_file()
    assert Path(daf.__file__).with_name("_daf.pyi").is_file()


def test_defaults_are_the_cli_s_except_the_threshold():
    p = inspect.signature(daf.fit).parameters
    assert p["threshold"].default == "q0.8"  # the CLI's default is auto (seconds, not ms)
    assert (p["chains"].default, p["iterations"].default, p["burn_in"].default) == (4, 20_000, 5_000)
    assert (p["seed"].default, tuple(p["periods"].default)) == (1, (25, 50, 75, 100))
