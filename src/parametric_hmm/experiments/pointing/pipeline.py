"""The pointing recognizer: a ParametricHMM over target positions on pointing features.

:class:`PointingRecognizer` trains on the re-anchored rays of
:class:`~.features.PointingFeatures`, keeps a calibration map per person
(:mod:`.rays`) and predicts the target of a complete or unfinished movement,
in the coordinates of the training targets.
"""

from __future__ import annotations

import copy

import numpy as np

from ...parametric.model import ParametricHMM
from .features import PointingFeatures
from .rays import ray_map, ray_rotation, unit_vectors, unsupervised_map

__all__ = ["PointingRecognizer", "nearest_target", "newton_step"]


def nearest_target(positions, targets):
    """Index of the target nearest to each position.

    Parameters
    ----------
    positions : array of shape (n, d) or (d,)
    targets : array of shape (n_targets, d)

    Returns
    -------
    int array of shape (n,) (or an int for one position)
    """
    positions = np.asarray(positions, dtype=float)
    targets = np.asarray(targets, dtype=float)
    distances = np.linalg.norm(positions[..., None, :] - targets, axis=-1)
    return np.argmin(distances, axis=-1)


def newton_step(values, step, spread):
    """Offset maximising a separable quadratic fit plus an isotropic Gaussian prior.

    ``values[i]`` holds the objective at ``-step, 0, +step`` along axis i
    (the centre value repeated). The fit gives slope g_i and curvature c_i;
    adding ``-|x|^2 / (2 spread^2)`` and maximising gives
    ``x_i = g_i / (1/spread^2 - c_i)``, where a convex fit (c_i > 0 beyond
    the prior's curvature) leaves that axis at 0. The step is held within
    one ``spread`` per axis (a trust region): the log-likelihood of a whole
    movement is flat near an exemplar and falls steeply further away, which
    a quadratic fitted on a small stencil does not see.

    Parameters
    ----------
    values : array of shape (d, 3)
    step, spread : float (> 0)

    Returns
    -------
    array of shape (d,)
    """
    values = np.asarray(values, dtype=float)
    slope = (values[:, 2] - values[:, 0]) / (2 * step)
    curvature = (values[:, 2] - 2 * values[:, 1] + values[:, 0]) / step**2
    precision = 1.0 / spread**2 - curvature
    offset = np.where(precision > 0, slope / np.where(precision > 0, precision, 1.0), 0.0)
    return np.clip(offset, -spread, spread)


_CALIBRATIONS = {"linear": ray_map, "rotation": ray_rotation}


def _score(hmm, X, complete):
    """Log-likelihood of time-normalised frames X: whole (``complete``) or as a prefix."""
    return hmm.score(X) if complete else hmm.score_prefix(X)


class PointingRecognizer:
    """A ParametricHMM over target positions, trained on pointing features.

    Parameters
    ----------
    eye, finger, directions, distance
        As for :class:`PointingFeatures`; the default names are those of
        :func:`parametric_hmm.datasets.load_vr_pointing`. By default the
        features are the sighting ray alone: adding the forearm direction
        helped when the test people were also in the training set but cost
        accuracy on new people (the manual's people-pointing page).
    n_states, n_samples, min_duration, max_duration, covariance_shrinkage
        As for :class:`~parametric_hmm.ParametricHMM`. The defaults were
        chosen by leave-one-participant-out on a real capture (the manual's
        pointing section): ten states over 50 time-normalised frames, and
        one covariance per state shared by every target
        (``covariance_shrinkage=1``), so that a held-out person's offsets
        do not pull the estimate toward targets whose exemplars happen to
        be more variable.
    target_spread : float or None
        Metres. The estimate is the most probable setting under a prior
        that the target is one of the training targets, known up to this
        standard deviation: the best-scoring target, moved by at most this
        much per axis toward higher likelihood. ``None``: the plain
        maximum-likelihood setting, anywhere on the grid. Across people
        the plain estimate slides along the line of sight, where the ray
        carries little information, and names the target about 8 points
        less often (the manual's people-pointing page).
    ray_concentration : float
        kappa, the concentration of the von Mises-Fisher term on the final
        ray that the choice of target adds to the exemplar models'
        per-frame log-likelihood (class docstring, "Choosing the target");
        0 leaves the likelihood alone. 600 (an angular spread of about
        2.3 degrees) was the best of 200, 300, 600, 1000 and 2000 on
        leave-one-participant-out folds 1, 4 and 7 of the real capture,
        not adapted and adapted on 5 movements (85.2 % and 95.6 %; 0 gives
        80.5 % and 88.8 %), and tied with 2000 on 10 (96.5 %).
    adapt_prior : float
        Weight, in movements, of the prior of the average person's map in
        :meth:`adapt`.
    calibration : {"linear", "rotation"}
        The form of a person's correction (below) and of the map
        :meth:`adapt` fits: a general linear map of the ray direction
        (:func:`ray_map`, nine unknowns; also corrects a person who
        over-rotates to the sides; 95.5 % against 88.2 % for a rotation on
        the people-mixed protocol of the manual's pointing page) or a
        rotation (:func:`ray_rotation`, three unknowns: for a few trials only).

    Personal calibration
    --------------------
    Each person sights along the eye-fingertip ray with a constant angular
    bias of their own (a few degrees, larger than the angle between two
    depths of a target seen from the eye). When labelled trials of a person
    are available (their trials in the training set, or a few known
    targets a new user points at first, :meth:`calibrate`), the recognizer
    keeps a 3x3 map per person that turns that person's rays into those of
    the average training person: ``C_s = P^-1 Q_s`` (a solve, not an
    inverse), where ``Q_s`` takes the person's final-frame eye-fingertip
    directions to the directions from their eye to the true targets and
    ``P`` does the same for all training trials pooled (:func:`ray_map` or
    :func:`ray_rotation`, see ``calibration``). ``predict(X, subject=s)``
    applies ``C_s`` to every frame's ray before the features are
    re-anchored; the
    model itself is the same for everybody, so without a subject, or with
    one that has no calibration, predictions are exactly those of the
    uncalibrated recognizer.

    Attributes
    ----------
    features_ : PointingFeatures
    model_ : ParametricHMM
    targets_ : array of shape (n_exemplars, 3)
        The training targets (the exemplar settings).
    population_map_ : array of shape (3, 3)
        ``P`` above.
    corrections_ : dict of str to array of shape (3, 3)
        ``C_s`` for every calibrated person: those named in the training
        set's ``subjects`` whose trials determine a map (targets in three
        or more directions not in one plane for ``"linear"``, two for
        ``"rotation"``; others are left uncalibrated) and those added by
        :meth:`calibrate`.
    adaptation_ : array of shape (3, 3) or None
        The correction :meth:`adapt` fitted to one unknown person (``C``
        above, from their map ``M``: ``P^-1 M``), applied when ``predict``
        is given no calibrated subject; ``None`` until then.

    Choosing the target
    -------------------
    For a complete movement, each training target m is scored by
    ``log P(X | m) / n + kappa * cos(angle_m)``: the per-frame
    log-likelihood of the corrected features under target m's exemplar
    model (n time-normalised frames) plus a von Mises-Fisher term on the
    final eye-fingertip direction ``d``, mapped by the person's map
    ``M = P C`` (``P`` for a person without a correction), against the
    direction from the final eye to target m. The exemplar models have
    learnt the average person's ray over the whole movement; the term
    says where this person's mapped ray ends. The best-scoring target is
    then refined as below (``target_spread``). An unfinished movement is
    scored by its prefix likelihood alone.

    Adaptation without labels
    -------------------------
    :meth:`adapt` fits a new person's map ``M`` from their unlabelled
    movements, by EM over the unknown targets (:func:`.rays.unsupervised_map`):
    the E step takes each movement's posterior over the training targets,
    the softmax of the scores above with the correction ``P^-1 M``; the M
    step the map (linear or a rotation, as ``calibration``) that best
    takes the final rays to the directions of those targets, weighted by
    the posteriors, with a prior of ``adapt_prior`` movements centred on
    the average person's map ``P``, where EM also starts. On
    leave-one-participant-out folds 1, 4 and 7 of the real capture,
    adapted on 10 movements: 96.5 % with a prior of 1, 96.8 % with 0.3 and
    94.3 % with 3 (on 5: 95.6, 95.3 and 92.5 %); ``calibration="rotation"``
    95.7 %.
    """

    def __init__(
        self,
        *,
        eye="headset",
        finger="index_finger",
        directions=(),
        distance=None,
        n_states=10,
        n_samples=50,
        min_duration=3,
        max_duration=7,
        covariance_shrinkage=1.0,
        target_spread=0.05,
        ray_concentration=600.0,
        calibration="linear",
        adapt_prior=1.0,
    ):
        self.eye = eye
        self.finger = finger
        self.directions = directions
        self.distance = distance
        self.n_states = n_states
        self.n_samples = n_samples
        self.min_duration = min_duration
        self.max_duration = max_duration
        self.covariance_shrinkage = covariance_shrinkage
        self.target_spread = target_spread
        self.ray_concentration = ray_concentration
        self.calibration = calibration
        self.adapt_prior = adapt_prior
        self.adaptation_ = None
        self.features_ = None
        self.model_ = None
        self.targets_ = None
        self.population_map_ = None
        self.corrections_ = {}
        self._stencils = None

    def fit(self, movements, *, progress=False):
        """Train on recorded pointing movements.

        Parameters
        ----------
        movements : MovementSet
            Its ``parameters`` are the targets (K, 3) in the coordinates of
            the tracked points, its ``point_names`` name the points; its
            ``subjects``, where named, get a personal calibration each.
        progress : bool

        Returns
        -------
        self
        """
        if self.calibration not in _CALIBRATIONS:
            raise ValueError(
                f"calibration must be one of {sorted(_CALIBRATIONS)}, got {self.calibration!r}."
            )
        if not (hasattr(movements, "point_names") and hasattr(movements, "settings")):
            raise TypeError(
                "fit needs a MovementSet with point_names and the targets as parameters, "
                f"got {type(movements).__name__}."
            )
        targets = np.asarray(movements.settings, dtype=float)
        if targets.ndim != 2 or targets.shape[1] != 3:
            raise ValueError(
                f"the parameters must be 3-D target positions, shape (K, 3), got {targets.shape}."
            )
        sequences = movements.sequences
        features = PointingFeatures(
            movements.point_names,
            eye=self.eye,
            finger=self.finger,
            directions=self.directions,
            distance=self.distance,
        ).fit(sequences, targets)
        model = ParametricHMM(
            n_states=self.n_states,
            n_samples=self.n_samples,
            min_duration=self.min_duration,
            max_duration=self.max_duration,
            covariance_shrinkage=self.covariance_shrinkage,
        )
        model.fit([features.transform(X) for X in sequences], targets, progress=progress)
        self.features_ = features
        self.model_ = model
        self.targets_ = model.exemplar_settings_
        self._stencils = None
        self.population_map_ = self._person_map(sequences, targets)
        self.corrections_ = {}
        self.adaptation_ = None
        subjects = np.array(getattr(movements, "subjects", [""] * len(sequences)))
        for subject in sorted(set(subjects) - {""}):
            mine = np.flatnonzero(subjects == subject)
            try:
                self.calibrate(subject, [sequences[i] for i in mine], targets[mine])
            except ValueError:  # too few directions to determine this person's map
                continue
        return self

    def _person_map(self, trials, targets):
        """``Q``: takes the trials' final eye-fingertip directions to their targets."""
        eyes, directions = zip(*(self.features_.final_rays(X) for X in trials), strict=True)
        to_targets = np.asarray(targets, dtype=float) - eyes
        return _CALIBRATIONS[self.calibration](np.array(directions), to_targets)

    def calibrate(self, subject, trials, targets):
        """Add (or replace) the personal calibration of one person.

        Parameters
        ----------
        subject : str
            The name to pass as ``predict(..., subject=...)``.
        trials : list of arrays of shape (n_frames_k, 3 * n_points), metres
            Complete movements of that person, each ending while pointing
            at its target; at least two targets in different directions
            (a linear map needs three not in one plane, a rotation two;
            on the real capture one trial at each of the 8 corners of the
            target grid calibrated a new person well).
        targets : array of shape (len(trials), 3), metres
            The target of each trial.

        Returns
        -------
        self
        """
        self._check_fitted()
        if not isinstance(subject, str) or not subject:
            raise TypeError(f"subject must be a non-empty string, got {subject!r}.")
        trials = list(trials)
        targets = np.asarray(targets, dtype=float)
        if targets.shape != (len(trials), 3):
            raise ValueError(
                f"targets must have shape ({len(trials)}, 3), one per trial, got {targets.shape}."
            )
        personal = self._person_map(trials, targets)
        self.corrections_[subject] = np.linalg.solve(self.population_map_, personal)
        return self

    def adapt(self, sequences):
        """A copy adapted to one new person from their unlabelled movements.

        This recognizer is left unchanged. The copy applies the fitted
        rotation (class docstring, "Adaptation without labels") whenever
        ``predict`` is given no calibrated subject; recognition costs the
        same as before.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, 3 * n_points), metres
            Complete movements of the person (each ending while pointing),
            targets unknown; one or more (with one, the prior holds the
            rotation near none).

        Returns
        -------
        PointingRecognizer

        Raises
        ------
        ValueError
            If no movement is given or a movement is malformed.
        """
        self._check_fitted()
        sequences = list(sequences)
        if not sequences:
            raise ValueError("adapt needs at least one movement of the person, got none.")
        rays = [self.features_.final_rays(X) for X in sequences]
        eyes = np.array([eye for eye, _ in rays])
        directions = np.array([direction for _, direction in rays])
        population = self.population_map_

        def posterior(mapping):
            correction = np.linalg.solve(population, mapping)
            scores = self._ray_scores(sequences, correction) + [
                self._exemplar_scores(
                    self.model_.time_normalise(
                        self.features_.transform(X, correction), complete=True
                    )
                )
                for X in sequences
            ]
            weights = np.exp(scores - scores.max(axis=1, keepdims=True))
            return weights / weights.sum(axis=1, keepdims=True)

        mapping = unsupervised_map(
            eyes,
            directions,
            self.targets_,
            form="linear" if self.calibration == "linear" else "rotation",
            centre=population,
            prior=self.adapt_prior,
            posterior=posterior,
        )
        adapted = copy.copy(self)
        adapted.adaptation_ = np.linalg.solve(population, mapping)
        return adapted

    def _stencil_blends(self, step):
        """Blend weights at +-step along each axis of every target.

        ``stencils[e][axis][side]`` is ``(indices, weights)``, computed once
        per step: inverting the layout's map for a setting costs more than
        scoring its model.
        """
        stencils = []
        for target in self.targets_:
            per_axis = []
            for axis in range(3):
                sides = []
                for sign in (-1.0, 1.0):
                    p = target.copy()
                    p[axis] += sign * step
                    interp = self.model_.interpolation(p, clip=True)
                    sides.append((interp.indices, interp.weights))
                per_axis.append(sides)
            stencils.append(per_axis)
        return step, stencils

    def _check_fitted(self):
        if self.model_ is None:
            raise ValueError("this PointingRecognizer is not trained yet: call fit(movements).")

    def predict(self, X, *, complete=True, subject=None):
        """The target position of one movement.

        Parameters
        ----------
        X : array of shape (n_frames, 3 * n_points), metres
        complete : bool
            ``False``: X is the start of a movement (its first frames, at
            the training frame rate), time-normalised by the factor of a
            movement of the exemplars' mean length; its prefix likelihood
            is maximised.
        subject : str or None
            Who is pointing: a person in :attr:`corrections_` gets their
            calibration applied (class docstring); ``None`` or a person
            without one gets the estimate with :attr:`adaptation_` (if
            adapted), else the uncalibrated one.

        Returns
        -------
        array of shape (3,)
            The setting estimate, in the coordinates of the training targets.
        """
        self._check_fitted()
        correction = self.corrections_.get(subject, self.adaptation_)
        features = self.features_.transform(X, correction)
        if self.target_spread is None:
            return self.model_.estimate(features, complete=complete).setting
        ray = self._ray_scores([X], correction)[0] if complete else 0.0
        return self._estimate_with_targets(features, complete, ray)

    def _ray_scores(self, sequences, correction):
        """``kappa * cos(angle)`` of each movement's mapped final ray to each target, (n, m)."""
        mapping = self.population_map_ if correction is None else self.population_map_ @ correction
        rays = [self.features_.final_rays(X) for X in sequences]
        eyes = np.array([eye for eye, _ in rays])
        turned = unit_vectors(np.array([d for _, d in rays]) @ mapping.T, "a mapped ray")
        to_targets = unit_vectors(self.targets_[None] - eyes[:, None], "a target direction")
        return self.ray_concentration * np.einsum("nmk,nk->nm", to_targets, turned)

    def _exemplar_scores(self, X, complete=True):
        """Per-frame log-likelihood of time-normalised features X under each exemplar, (m,)."""
        return np.array([_score(hmm, X, complete) for hmm in self.model_.exemplar_models_]) / len(X)

    def _estimate_with_targets(self, features, complete, ray):
        """MAP setting under a prior of targets at the exemplar settings.

        The prior is a mixture of isotropic Gaussians of standard deviation
        s (``target_spread``) centred on the targets. With s well below the
        targets' spacing it puts nearly all its mass within a few s of them,
        so the maximum lies next to the target whose exemplar model scores
        X highest, where the prior is that target's Gaussian alone: the
        estimate is that target moved by one Newton step of
        ``log P(X | p) + log N(p; target, s^2 I)`` fitted on a stencil of
        +-s/4 around it (:func:`newton_step`). ``ray``: the final ray's
        term added to each target's per-frame score (array of shape (m,),
        or 0) when choosing that target.
        """
        model, targets, spread = self.model_, self.targets_, self.target_spread
        X = model.time_normalise(features, complete=complete)
        step = 0.25 * spread
        if self._stencils is None or self._stencils[0] != step:
            self._stencils = self._stencil_blends(step)
        stencils = self._stencils[1]
        per_frame = self._exemplar_scores(X, complete)
        best = int(np.argmax(per_frame + ray))
        values = np.empty((3, 3))
        values[:, 1] = per_frame[best] * len(X)
        for axis in range(3):
            for column in (0, 2):
                indices, weights = stencils[best][axis][column // 2]
                values[axis, column] = _score(model.blend(indices, weights), X, complete)
        return targets[best] + newton_step(values, step, spread)

    def predict_target(self, X, *, complete=True, subject=None):
        """Index into :attr:`targets_` of the target nearest to :meth:`predict`."""
        estimate = self.predict(X, complete=complete, subject=subject)
        return int(nearest_target(estimate, self.targets_))
