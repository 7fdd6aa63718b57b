"""Teachers, the queries they answer, and the label store that keeps every answer.

Every learner asks a teacher a query (:class:`Choice`, :class:`Rating`, :class:`Comparison`,
:class:`Ranking`) and gets an answer (:class:`ChoiceAnswer`, :class:`RatingAnswer`,
:class:`ComparisonAnswer`, :class:`RankingAnswer`). Teachers implement one protocol per kind
(:class:`ChoiceTeacher`, :class:`RatingTeacher`, :class:`ComparisonTeacher`,
:class:`RankingTeacher`); :class:`RecordingTeacher` commits every answer to a
:class:`LabelStore` before returning it, and :class:`ReplayTeacher` answers from one.
"""

from oracles.labels.recording import RecordingTeacher
from oracles.labels.replay import ReplayTeacher
from oracles.labels.store import SCHEMA_VERSION, LabelStore, StoredAnswer
from oracles.protocols import (
    ChoiceTeacher,
    ComparisonTeacher,
    RankingTeacher,
    RatingTeacher,
    Teacher,
    ask,
    teacher_method,
)
from oracles.queries import (
    ANSWER_TYPES,
    MU_VALUES,
    QUERY_TYPES,
    SCREENS,
    SEGMENT_KEY,
    Answer,
    Choice,
    ChoiceAnswer,
    Comparison,
    ComparisonAnswer,
    Highlight,
    Option,
    Query,
    Ranking,
    RankingAnswer,
    Rating,
    RatingAnswer,
    answer_from_payload,
    check_answer,
    query_from_payload,
    shows_segments,
)
from oracles.simulated.cup_and_ball import (
    HumanComparer,
    HumanStarRater,
    ObjectiveComparer,
    ObjectiveRater,
    StarMap,
)
from oracles.simulated.multi_objective import MultiObjectiveTeacher
from oracles.simulated.preference_space import PreferenceSpaceUser
from oracles.simulated.scripted import ScriptedTeacher

__all__ = [
    "ANSWER_TYPES",
    "MU_VALUES",
    "QUERY_TYPES",
    "SCHEMA_VERSION",
    "SCREENS",
    "SEGMENT_KEY",
    "Answer",
    "Choice",
    "ChoiceAnswer",
    "ChoiceTeacher",
    "Comparison",
    "ComparisonAnswer",
    "ComparisonTeacher",
    "Highlight",
    "HumanComparer",
    "HumanStarRater",
    "LabelStore",
    "MultiObjectiveTeacher",
    "ObjectiveComparer",
    "ObjectiveRater",
    "Option",
    "PreferenceSpaceUser",
    "Query",
    "Ranking",
    "RankingAnswer",
    "RankingTeacher",
    "Rating",
    "RatingAnswer",
    "RatingTeacher",
    "RecordingTeacher",
    "ReplayTeacher",
    "ScriptedTeacher",
    "StarMap",
    "StoredAnswer",
    "Teacher",
    "answer_from_payload",
    "ask",
    "check_answer",
    "query_from_payload",
    "shows_segments",
    "teacher_method",
]
