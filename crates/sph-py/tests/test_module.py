"""The package: layout, version, exports, exception tree and documentation."""

import inspect
import re

import pytest

import sph_swarm
from sph_swarm import _sph_swarm


def test_version_matches_cargo() -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+", sph_swarm.__version__)
    assert sph_swarm.__version__ == _sph_swarm.__version__


def test_all_is_complete_and_exported() -> None:
    for name in sph_swarm.__all__:
        assert hasattr(sph_swarm, name), name
    public = {n for n in dir(_sph_swarm) if not n.startswith("_")}
    assert public <= set(sph_swarm.__all__), public - set(sph_swarm.__all__)


def test_extension_is_private_and_typed() -> None:
    assert sph_swarm._sph_swarm.__name__ == "sph_swarm._sph_swarm"
    files = inspect.getfile(sph_swarm)
    assert files.endswith("__init__.py")
    import importlib.resources as r

    assert (r.files("sph_swarm") / "py.typed").is_file()
    assert (r.files("sph_swarm") / "_sph_swarm.pyi").is_file()


@pytest.mark.parametrize(
    "name", ["ParameterError", "InputError", "ScenarioError", "SimulationError"]
)
def test_exception_tree(name: str) -> None:
    exc = getattr(sph_swarm, name)
    assert issubclass(exc, sph_swarm.SphSwarmError)
    assert issubclass(sph_swarm.SphSwarmError, Exception)
    assert exc.__module__ == "sph_swarm"
    assert issubclass(exc, ValueError) == (name in ("ParameterError", "InputError"))


def _public_members(obj: object) -> list[tuple[str, object]]:
    return [(n, getattr(obj, n)) for n in dir(obj) if not n.startswith("_")]


def test_every_public_name_has_a_docstring() -> None:
    missing = []
    for name in sph_swarm.__all__:
        if name == "__version__":
            continue
        obj = getattr(sph_swarm, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member, value in _public_members(obj):
                if not (getattr(value, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{member}")
    assert not missing, missing
