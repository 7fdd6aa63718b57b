"""The label store: every query and answer, on SQLite, committed before the learner sees it.

One file per run (``labels.sqlite``) with three tables::

    meta(key TEXT PRIMARY KEY, value TEXT)             -- schema_version, created
    queries(id TEXT PRIMARY KEY, kind TEXT, created REAL, session TEXT, payload TEXT)
    answers(seq INTEGER PRIMARY KEY AUTOINCREMENT, query_id TEXT REFERENCES queries(id),
            teacher TEXT, created REAL, payload TEXT, session TEXT)

``id`` is the query's content id (:attr:`oracles.queries.Choice.query_id`), ``created`` is Unix
time in seconds, ``payload`` is the canonical JSON of ``to_payload()``. Since schema version 2
no two answers agree in ``(query_id, teacher, created, payload)`` (a UNIQUE index): that is what
makes imports idempotent even when two run at once. A version-1 store is migrated when it is
opened (exact duplicate rows, which only concurrent imports made, are dropped, keeping the first).
Since schema version 3 each answer keeps the session it was given in (a query is stored once,
by content, with the session that stored it first, so one query answered in two sessions, e.g.
two conditions of one seed in a run folder, has one session but two answers, one per session);
a version-2 store's answers get their query's session when it is opened.
The database runs in WAL mode with ``synchronous=FULL``: :meth:`LabelStore.record_answer` returns
only after the answer's transaction is committed and synced, so a crash (even SIGKILL or power
loss) loses no answer a caller has seen. Answers are only ever appended (apart from that
migration); ``seq`` orders them. A file that cannot be read as a label store (damaged pages
included) raises :class:`~oracles.errors.LabelStoreError` naming it.

The code is split by job, and every name is imported from here:

- :mod:`oracles.labels.store.tables`: the table layout, :data:`SCHEMA_VERSION`, creating the
  tables, checking an opened file's version and migrating versions 1 and 2;
- :mod:`oracles.labels.store.reads`: :class:`StoredAnswer` and the reads (``answers``,
  ``pending``, ``count``, ...);
- :mod:`oracles.labels.store.writes`: :class:`AnswerRow`, :func:`check_teacher` and the writes
  (``add_query``, ``record_answer``, ``record_answers``);
- :mod:`oracles.labels.store.label_store`: :class:`LabelStore` (opening and closing, over the
  reads and writes) and :class:`UsesLabelStore`.

The errors (:class:`~oracles.errors.AlreadyAnsweredError`,
:class:`~oracles.errors.DuplicateAnswerError`, :class:`~oracles.errors.ConflictingAnswerError`)
live in :mod:`oracles.errors` and are importable from here as before.
"""

from oracles.errors import AlreadyAnsweredError, ConflictingAnswerError, DuplicateAnswerError
from oracles.labels.store.label_store import LabelStore
from oracles.labels.store.label_store import UsesLabelStore as UsesLabelStore  # for teachers
from oracles.labels.store.label_store import check_new_store as check_new_store  # the CLI
from oracles.labels.store.label_store import check_store_parent as check_store_parent  # jsonl
from oracles.labels.store.reads import ANY_SESSION, StoredAnswer
from oracles.labels.store.tables import SCHEMA_VERSION
from oracles.labels.store.writes import AnswerRow, EncodedAnswer, check_teacher

__all__ = [
    "LabelStore",
    "StoredAnswer",
    "ANY_SESSION",
    "AnswerRow",
    "EncodedAnswer",
    "SCHEMA_VERSION",
    "AlreadyAnsweredError",
    "ConflictingAnswerError",
    "DuplicateAnswerError",
    "check_teacher",
]
