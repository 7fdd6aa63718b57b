"""The kinds of feedback a teacher gives: defined once, imported everywhere.

=============  ===============================================================================
``FeedbackKind``  the four kinds of segment feedback a reward ensemble learns from and a
               preference learner (PEBBLE, PrefPPO) asks for: ``comparison`` (two segments, one
               preferred), ``rating`` (one segment, stars), ``choice`` (best of k segments),
               ``ranking`` (k segments ordered)
``LabelKind``     those four and ``text``: a comparison explained in words, per objective
               (MOSAIC; multi-objective tasks only). The experiments compare all five.
=============  ===============================================================================

Adding a kind: extend the Literal here, give it a loss and an answer in
:mod:`agents.common.reward_models` and :mod:`agents.common.feedback_kinds`, and a query method
in :data:`oracles.protocols.METHODS` of the same name.
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = ["FEEDBACK_KINDS", "FeedbackKind", "LABEL_KINDS", "LabelKind", "TEXT_KIND"]

FeedbackKind = Literal["comparison", "rating", "choice", "ranking"]
"""A kind of segment feedback; each is asked with the query method of the same name in
:data:`oracles.protocols.METHODS`."""

FEEDBACK_KINDS: tuple[str, ...] = get_args(FeedbackKind)
"""The segment-feedback kinds, comparisons (PEBBLE's own) first."""

TEXT_KIND = "text"
"""An explained comparison (MOSAIC): which segment is better, and why, in words."""

LabelKind = Literal["comparison", "rating", "choice", "ranking", "text"]
"""A kind the experiments compare: the segment kinds and text."""

LABEL_KINDS: tuple[str, ...] = get_args(LabelKind)
"""Every kind the experiments compare, in the order of their tables."""

assert LABEL_KINDS == (*FEEDBACK_KINDS, TEXT_KIND), "LabelKind must extend FeedbackKind by text"
