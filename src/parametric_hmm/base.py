"""scikit-learn's estimator protocol (``get_params``/``set_params``) without the dependency.

The models take only keyword hyperparameters and store each unchanged under
its own name, so :func:`sklearn.base.clone`, ``GridSearchCV`` and
``cross_val_score`` work on them; fitted state lives in attributes ending in
``_``. scikit-learn itself is not needed at run time (it is a test
dependency): the protocol is a dozen lines, and the core depends on NumPy
and SciPy only.
"""

from __future__ import annotations

import inspect
from typing import Any

__all__ = ["ParamsMixin", "fresh_copy"]


class ParamsMixin:
    """``get_params``/``set_params`` read from the keyword arguments of ``__init__``."""

    _estimator_type: str | None = None
    """``"classifier"`` for a classifier (scikit-learn's tag), else None."""

    def __sklearn_tags__(self):
        """scikit-learn's estimator tags; called only by scikit-learn, which is then importable.

        Inputs are lists of (n_frames, n_dims) arrays, validated by the models themselves.
        """
        from sklearn.utils import ClassifierTags, InputTags, Tags, TargetTags

        classifier = self._estimator_type == "classifier"
        return Tags(
            estimator_type=self._estimator_type,
            target_tags=TargetTags(required=classifier),
            classifier_tags=ClassifierTags() if classifier else None,
            no_validation=True,
            input_tags=InputTags(two_d_array=False, three_d_array=True),
        )

    @classmethod
    def _param_names(cls) -> list[str]:
        return sorted(
            name
            for name, parameter in inspect.signature(cls.__init__).parameters.items()
            if name != "self"
            and parameter.kind not in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD)
        )

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The hyperparameters, ``name -> value``; with ``deep``, also ``name__sub`` of
        hyperparameters that are estimators themselves."""
        params = {}
        for name in self._param_names():
            value = getattr(self, name)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                params.update((f"{name}__{k}", v) for k, v in value.get_params().items())
            params[name] = value
        return params

    def set_params(self, **params) -> ParamsMixin:
        """Set hyperparameters by name (``name__sub`` for nested estimators); returns self.

        Raises
        ------
        ValueError
            If a name is not a hyperparameter of this estimator.
        """
        valid = self._param_names()
        nested: dict[str, dict[str, Any]] = {}
        for key, value in params.items():
            name, _, sub = key.partition("__")
            if name not in valid:
                raise ValueError(
                    f"{name!r} is not a hyperparameter of {type(self).__name__}; "
                    f"valid ones are {valid}."
                )
            if sub:
                nested.setdefault(name, {})[sub] = value
            else:
                setattr(self, name, value)
        for name, sub_params in nested.items():
            getattr(self, name).set_params(**sub_params)
        return self

    def __repr__(self) -> str:
        defaults = inspect.signature(type(self).__init__).parameters
        changed = [
            f"{name}={getattr(self, name)!r}"
            for name in self._param_names()
            if defaults[name].default is inspect.Parameter.empty
            or not _same(getattr(self, name), defaults[name].default)
        ]
        return f"{type(self).__name__}({', '.join(changed)})"


def _same(value, default) -> bool:
    try:
        return bool(value == default) and type(value) is type(default)
    except (TypeError, ValueError):  # arrays compare element-wise
        return False


def fresh_copy(estimator):
    """An unfitted estimator with the same hyperparameters (scikit-learn's ``clone``, shallow)."""
    return type(estimator)(**estimator.get_params(deep=False))
