"""Exceptions raised, and warnings given, by prefenvs, agents and oracles.

All domain errors derive from :class:`PrefenvsError` (as Gymnasium's ``gymnasium.error`` does),
so a caller can catch everything the toolkit raises on purpose with one ``except``. The
warnings are :class:`UserWarning` subclasses, so ``warnings.filterwarnings`` can single one
out by its class.
"""

from __future__ import annotations


class PrefenvsError(Exception):
    """Base class of every error prefenvs raises on purpose."""


class DemonstrationError(PrefenvsError, ValueError):
    """A demonstration file or array cannot be used (missing, wrong shape, NaN, ...)."""


class ConfigError(PrefenvsError, ValueError):
    """An experiment config is invalid; the message names the file and the key."""


class LabelStoreError(PrefenvsError):
    """A label store is unreadable, of an unknown schema version, or used inconsistently."""


class AlreadyAnsweredError(LabelStoreError):
    """An answer was recorded with ``exclusive=True`` for a query that already has one.

    Raised by :meth:`oracles.labels.store.LabelStore.record_answer`. Attributes
    ``query_id``, ``seq`` and ``teacher`` name the answer that was there first (so a caller
    can word its own message, e.g. without the store's path).
    """

    def __init__(self, message: str, *, query_id: str = "", seq: int = 0, teacher: str = ""):
        super().__init__(message)
        self.query_id = query_id
        self.seq = seq
        self.teacher = teacher


class DuplicateAnswerError(LabelStoreError):
    """``LabelStore.record_answers`` with ``on_duplicate="error"`` met a stored answer.

    Raised by :meth:`oracles.labels.store.LabelStore.record_answers`, naming the first one.
    """


class ConflictingAnswerError(LabelStoreError):
    """Two different answers of one teacher to one query at one ``created``; nothing written.

    Raised by :meth:`oracles.labels.store.LabelStore.record_answers` for the second of them.

    Attributes: ``index`` (the refused row), ``seq`` (the stored answer it contradicts, or
    None if that answer is an earlier row of the same call) and ``earlier_index`` (that row,
    or None if the answer was stored before).
    """

    def __init__(self, message: str, *, index: int, seq: int | None,
                 earlier_index: int | None):
        super().__init__(message)
        self.index = index
        self.seq = seq
        self.earlier_index = earlier_index


class NoAnswerError(PrefenvsError, LookupError):
    """A replay teacher was asked a query for which it holds no recorded answer."""


class ObjectiveMismatchError(PrefenvsError, ValueError):
    """The objectives given do not match the environment's reward dimension."""


class RunFolderError(PrefenvsError, ValueError):
    """A run folder (``--out``) cannot be used: not a folder, outside reach, or holding links."""


class RunFolderBusy(RunFolderError):
    """Another live process holds the run folder's lock; the folder was left untouched."""


class TiedSegmentsWarning(UserWarning):
    """Most segment pairs of a feedback round have equal true returns: nothing to learn there.

    Given once per learner (:func:`agents.common.ties.warn_on_ties`), e.g. on Acrobot-v1 or
    MountainCar-v0, whose reward is the same every step, so that every segment of one length
    returns the same.
    """


class FeedbackBudgetWarning(UserWarning):
    """An experiment config asks more queries than its env steps hold feedback rounds for.

    Given when the config is loaded (``prefenvs.experiments.guards.warn_short_budget``).
    """
