import re

import numpy as np
import pytest

from oracles import (
    Choice,
    ChoiceAnswer,
    ChoiceTeacher,
    Comparison,
    ComparisonAnswer,
    ComparisonTeacher,
    LabelStore,
    Option,
    Rating,
    RatingAnswer,
    RatingTeacher,
    RecordingTeacher,
    ReplayTeacher,
    ask,
)
from oracles.errors import LabelStoreError, NoAnswerError


class ToyTeacher:
    """Deterministic answers computed from the query content."""

    def __init__(self):
        self.calls = 0

    def choose(self, query):
        self.calls += 1
        return ChoiceAnswer(int(np.argmin([o.objectives.sum() for o in query.options])))

    def rate(self, query):
        self.calls += 1
        lo, hi = query.scale
        return RatingAnswer(lo + int(abs(query.rollout.sum()) * 10) % (hi - lo + 1))

    def compare(self, query):
        self.calls += 1
        a, b = np.abs(query.seg0).sum(), np.abs(query.seg1).sum()
        return ComparisonAnswer(0.0 if a < b else 1.0, text="smaller is better")


class OnlyRates:
    def rate(self, query):
        return RatingAnswer(1)


def make_session(seed, n=6):
    rng = np.random.default_rng(seed)
    queries = []
    for i in range(n):
        if i % 3 == 0:
            queries.append(
                Choice(tuple(Option(rng.normal(size=(4, 2)), rng.random(2)) for _ in range(3)))
            )
        elif i % 3 == 1:
            queries.append(Rating(rng.normal(size=(5, 2))))
        else:
            queries.append(Comparison(rng.normal(size=(3, 2)), rng.normal(size=(3, 2))))
    return queries


@pytest.fixture
def recorded(tmp_path):
    path = tmp_path / "labels.sqlite"
    inner = ToyTeacher()
    with RecordingTeacher(inner, path, "toy", session="run-1") as teacher:
        answers = [ask(teacher, q) for q in make_session(0)]
    return path, answers


def test_recording_teacher_commits_each_answer(tmp_path):
    inner = ToyTeacher()
    with LabelStore(tmp_path / "labels.sqlite") as store:
        teacher = RecordingTeacher(inner, store, "toy")
        assert isinstance(teacher, ChoiceTeacher)
        assert isinstance(teacher, RatingTeacher)
        assert isinstance(teacher, ComparisonTeacher)
        for k, query in enumerate(make_session(0), start=1):
            answer = ask(teacher, query)
            # committed before it was returned: a second connection sees it
            with LabelStore(store.path, create=False) as other:
                assert len(other) == k
                assert other.latest_answer(query.query_id).answer == answer
        assert inner.calls == 6 and store.pending() == []
        assert store.teachers() == ["toy"]


def test_recording_teacher_errors(tmp_path):
    with LabelStore(tmp_path / "labels.sqlite") as store:
        teacher = RecordingTeacher(OnlyRates(), store)
        assert teacher.teacher_id == "OnlyRates"
        choice = make_session(0)[0]
        msg = "OnlyRates cannot answer choice queries: it has no method choose()"
        with pytest.raises(TypeError, match=re.escape(msg)):
            teacher.choose(choice)
        assert store.n_queries == 0  # nothing written for a kind the teacher lacks
        with pytest.raises(TypeError, match=re.escape("expected a Rating query, got Choice")):
            teacher.rate(choice)

        class Liar:
            def rate(self, query):
                return RatingAnswer(0)

        rating = make_session(0)[1]
        with pytest.raises(ValueError, match=re.escape("Liar gave an invalid answer to rating")):
            RecordingTeacher(Liar(), store, "liar").rate(rating)
        assert len(store) == 0 and store.pending() == [rating]  # asked, never answered


def test_replay_content_mode(recorded):
    path, answers = recorded
    with ReplayTeacher(path) as replay:
        assert isinstance(replay, ComparisonTeacher)
        # same queries, rebuilt from the same seed, in another order
        queries = make_session(0)
        order = [5, 0, 3, 1, 4, 2]
        assert [ask(replay, queries[i]) for i in order] == [answers[i] for i in order]
        # asking again returns the (last) recorded answer again
        assert replay.rate(queries[1]) == answers[1]


def test_replay_content_mode_cycles_repeated_queries(tmp_path):
    query = make_session(0)[1]
    with LabelStore(tmp_path / "l.sqlite") as store:
        store.record_answer(query, RatingAnswer(2), "a")
        store.record_answer(query, RatingAnswer(4), "b")
        store.record_answer(query, RatingAnswer(5), "a")
        replay = ReplayTeacher(store)
        assert [replay.rate(query).stars for _ in range(4)] == [2, 4, 5, 5]
        only_a = ReplayTeacher(store, teacher="a")
        assert [only_a.rate(query).stars for _ in range(3)] == [2, 5, 5]
        only_a.reset()
        assert only_a.rate(query).stars == 2


def test_replay_no_answer_error(recorded):
    path, _ = recorded
    other = make_session(1)[2]
    with ReplayTeacher(path) as replay:
        msg = (
            f"ReplayTeacher has no answer for comparison query {other.query_id}: no recorded "
            "comparison query has its content id, which covers the query's arrays and its "
            "context, so a re-run must ask bit-identical queries (match='content'; label store "
            f"{path} holds 6 answers); either re-run the learner with share_true_reward=True"
        )
        with pytest.raises(NoAnswerError, match=re.escape(msg)):
            replay.compare(other)
    with ReplayTeacher(path, teacher="nobody") as replay:
        with pytest.raises(NoAnswerError, match=re.escape("holds 0 answers from teacher 'nobody'")):
            replay.compare(make_session(0)[2])
    assert issubclass(NoAnswerError, LookupError)


def test_replay_order_mode(recorded):
    path, answers = recorded
    with ReplayTeacher(path, match="order") as replay:
        # different content (another seed), same kinds in the same order
        queries = make_session(1)
        assert replay.remaining == 6
        assert [ask(replay, q) for q in queries[:2]] == answers[:2]
        # a kind mismatch is an error and does not consume the answer
        with pytest.raises(
            NoAnswerError,
            match=re.escape("the next recorded answer (seq 3) answers a comparison query"),
        ):
            replay.rate(queries[1])
        assert [ask(replay, q) for q in queries[2:]] == answers[2:]
        assert replay.remaining == 0
        with pytest.raises(
            NoAnswerError, match=re.escape("every recorded answer was already replayed")
        ):
            replay.rate(queries[1])
        replay.reset()
        assert replay.choose(queries[0]) == answers[0]


def test_replay_order_mode_checks_fit(tmp_path):
    path = tmp_path / "l.sqlite"
    rng = np.random.default_rng(0)
    big = Choice(tuple(Option(rng.normal(size=(2, 2)), rng.random(2)) for _ in range(5)))
    small = Choice((Option(rng.normal(size=(2, 2)), rng.random(2)),))
    with LabelStore(path) as store:
        store.record_answer(big, ChoiceAnswer(4), "t")
    with ReplayTeacher(path, match="order") as replay:
        with pytest.raises(
            NoAnswerError, match=re.escape("the recorded answer seq 1 does not fit")
        ):
            replay.choose(small)
        assert replay.choose(big) == ChoiceAnswer(4)


def test_replay_arguments(tmp_path, recorded):
    path, _ = recorded
    with pytest.raises(ValueError, match=re.escape("match must be one of ('content', 'order')")):
        ReplayTeacher(path, match="fuzzy")
    with pytest.raises(LabelStoreError, match=re.escape("no label store at")):
        ReplayTeacher(tmp_path / "nope.sqlite")
    assert not (tmp_path / "nope.sqlite").exists()
    with ReplayTeacher(path) as replay:
        with pytest.raises(TypeError, match=re.escape("ReplayTeacher.rate() takes a Rating")):
            replay.rate(make_session(0)[0])


def test_recorded_session_metadata(recorded):
    path, _ = recorded
    with LabelStore(path, create=False) as store:
        assert store.queries(session="run-1") == make_session(0)
        assert store.teachers() == ["toy"]


def test_replaying_a_simulated_session_by_content_names_the_cause_and_both_remedies(tmp_path):
    """A simulated teacher's queries carry true rewards; a re-run's ReplayTeacher gets none."""
    from oracles.labels.jsonl import export_labels, replay_from_file

    rng = np.random.default_rng(0)
    seg0, seg1 = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    recorded = Comparison(seg0, seg1, context={"true_rewards": [[1.0] * 5, [0.0] * 5]})
    rerun = Comparison(seg0, seg1)  # the same segments, asked without the true rewards
    with LabelStore(tmp_path / "run.sqlite") as store:
        store.record_answer(recorded, ComparisonAnswer(0.0), "scripted-oracle")
        export_labels(store, tmp_path / "labels.jsonl")
    replay = replay_from_file(tmp_path / "labels.jsonl")
    with pytest.raises(NoAnswerError) as info:
        replay.compare(rerun)
    message = str(info.value)
    assert "no answer was recorded for it" not in message
    assert "carry a simulated teacher's true rewards in their context ('true_rewards')" in message
    assert "share_true_reward=True" in message and 'match="order"' in message
    assert f"labels file {tmp_path / 'labels.jsonl'} holds 1 answers" in message
    assert "prefenvs-replay-" not in message  # not the temporary store the user never made
    replay.close()
    ordered = replay_from_file(tmp_path / "labels.jsonl", match="order")  # the remedy works
    assert ordered.compare(rerun) == ComparisonAnswer(0.0)
    ordered.close()
