"""Deprecated module paths: the flat layout's module names, kept importable.

``import parametric_hmm.grid`` (or ``from parametric_hmm.grid import X``)
still works and warns with a :class:`DeprecationWarning` naming the new
path. An alias is a module of its own whose attributes are looked up in the
new modules, so it holds no copy of anything; setting an attribute on it
changes nothing in the new module. The changelog lists every alias.
"""

from __future__ import annotations

import functools
import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

__all__ = ["ALIASES", "deprecated_name", "install", "renamed_keyword"]

ALIASES = {
    "arrays": ("_validation", "preprocessing.settings"),
    "blending": ("parametric.blending",),
    "distributed": ("execution.cluster",),
    "estimator": ("base",),
    "gaussian": ("_core.gaussian",),
    "gradient": ("hmm.gradient",),
    "grid": ("layouts", "layouts.grid"),
    "likelihood_bound": ("parametric.likelihood_bound",),
    "linear_layout": ("layouts.linear",),
    "minimum_jerk": ("trajectory.minimum_jerk",),
    "parallel": ("execution.local",),
    "persistence": ("io.model_files",),
    "pointing": (
        "experiments.pointing.pipeline",
        "experiments.pointing.features",
        "experiments.pointing.rays",
    ),
    "scattered": ("layouts.scattered",),
    "streaming": ("recognition.streaming",),
    "datasets.preprocessing": ("preprocessing.resampling",),
    "datasets.gaps": ("preprocessing.gaps",),
}
"""Old path (below ``parametric_hmm``) -> the new modules its names now live in."""

_PACKAGE = __name__.rpartition(".")[0]


class _AliasModule(types.ModuleType):
    """An old module path whose attributes resolve in the new modules."""

    def __init__(self, name: str, targets: tuple[str, ...]):
        super().__init__(name)
        self._targets = [f"{_PACKAGE}.{t}" for t in targets]
        self.__doc__ = f"Deprecated alias of {', '.join(self._targets)}."

    def __getattr__(self, attribute: str):
        if attribute.startswith("__"):
            raise AttributeError(attribute)
        for target in self._targets:
            module = importlib.import_module(target)
            if hasattr(module, attribute):
                return getattr(module, attribute)
        raise AttributeError(f"module {self.__name__!r} has no attribute {attribute!r}")

    def __dir__(self):
        names = set()
        for target in self._targets:
            names.update(getattr(importlib.import_module(target), "__all__", ()))
        return sorted(names)


class _AliasFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path=None, target=None):
        old = fullname[len(_PACKAGE) + 1 :] if fullname.startswith(_PACKAGE + ".") else None
        if old not in ALIASES:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        old = spec.name[len(_PACKAGE) + 1 :]
        new = " or ".join(f"{_PACKAGE}.{t}" for t in ALIASES[old])
        warnings.warn(
            f"{spec.name} is deprecated: import from {new} (the names re-exported by "
            f"{_PACKAGE} itself are the stable ones).",
            DeprecationWarning,
            stacklevel=2,
        )
        return _AliasModule(spec.name, ALIASES[old])

    def exec_module(self, module):
        """Nothing to run: the alias resolves its attributes on use."""


def install() -> None:
    """Put the alias finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _AliasFinder) for f in sys.meta_path):
        sys.meta_path.append(_AliasFinder())


def old_attribute(name: str):
    """The alias module for ``parametric_hmm.<name>`` if it is an old top-level path."""
    if name in ALIASES:
        return importlib.import_module(f"{_PACKAGE}.{name}")
    raise AttributeError(f"module {_PACKAGE!r} has no attribute {name!r}")


def deprecated_name(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn that an attribute or keyword ``old`` is now called ``new`` (see the changelog)."""
    warnings.warn(
        f"{old} is deprecated: use {new} (a setting is the value of the movement's "
        "continuous variable; parameters are the model's means and covariances).",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def renamed_keyword(old: str, new: str):
    """Decorator: accept the deprecated keyword ``old`` of a function as ``new`` (warning)."""

    def decorate(function):
        # A constructor is named by its class, anything else by its own name.
        qualname = function.__qualname__
        name = (
            qualname[: -len(".__init__")] if qualname.endswith(".__init__") else function.__name__
        )

        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            if old in kwargs:
                if new in kwargs:
                    raise TypeError(f"{name} got both {new}= and its old name {old}=")
                deprecated_name(f"{name}({old}=...)", f"{new}=")
                kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        return wrapper

    return decorate
