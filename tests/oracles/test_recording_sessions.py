"""RecordingTeacher's answer reuse is scoped to its session: runs sharing a store stay apart."""

import numpy as np
import pytest

from oracles import LabelStore, Rating, RatingAnswer, RecordingTeacher


class FixedRater:
    """A person (no true rewards) who gives every clip the same stars; counts the asks."""

    def __init__(self, stars: int):
        self.stars, self.calls = stars, 0

    def rate(self, query: Rating) -> RatingAnswer:
        self.calls += 1
        return RatingAnswer(self.stars)


def _query(i: int = 0) -> Rating:
    return Rating(np.arange(6.0).reshape(3, 2) + i)


def test_two_sessions_asking_one_query_each_get_their_own_teachers_answer(tmp_path):
    path, q = tmp_path / "labels.sqlite", _query()
    a, b = FixedRater(2), FixedRater(4)
    with RecordingTeacher(a, path, "a", session="cond-a", reuse_answers=True) as first:
        assert first.rate(q).stars == 2
    with RecordingTeacher(b, path, "b", session="cond-b", reuse_answers=True) as second:
        assert second.rate(q).stars == 4  # asked, not handed cond-a's answer
    assert (a.calls, b.calls) == (1, 1)
    with LabelStore(path) as store:
        assert [(s.teacher, s.session, s.answer.stars) for s in store.answers()] == [
            ("a", "cond-a", 2), ("b", "cond-b", 4)]
        assert store.latest_answer(q.query_id, session="cond-a").answer.stars == 2
        assert store.latest_answer(q.query_id).answer.stars == 4  # any session: the last
        assert store.queries(session="cond-b") == [q]  # stored by cond-a, answered in cond-b
        assert store.latest_answer(q.query_id, session="cond-c") is None
    again = FixedRater(5)  # cond-b resumed: its own answer comes back, nobody is asked
    with RecordingTeacher(again, path, "b", session="cond-b", reuse_answers=True) as resumed:
        assert resumed.rate(q).stars == 4 and again.calls == 0


def test_store_scope_reuses_any_sessions_answer(tmp_path):
    path, q = tmp_path / "labels.sqlite", _query()
    with RecordingTeacher(FixedRater(2), path, "a", session="cond-a") as first:
        first.rate(q)
    b = FixedRater(4)
    with RecordingTeacher(b, path, "b", session="cond-b", reuse_answers=True,
                          reuse_scope="store") as second:
        assert second.rate(q).stars == 2 and b.calls == 0  # the person is not asked again
    with LabelStore(path) as store:
        assert len(store) == 1  # nothing new recorded


def test_without_a_session_only_answers_given_without_one_are_reused(tmp_path):
    path, q = tmp_path / "labels.sqlite", _query()
    with RecordingTeacher(FixedRater(2), path, "a", session="cond-a") as first:
        first.rate(q)
    c = FixedRater(3)
    with RecordingTeacher(c, path, "c", reuse_answers=True) as none:
        assert none.rate(q).stars == 3 and none.rate(q).stars == 3
    assert c.calls == 1  # its own (session-less) answer reused the second time
    with LabelStore(path) as store:
        assert [s.session for s in store.answers()] == ["cond-a", None]
        assert [s.answer.stars for s in store.answers(session=None)] == [3]


def test_bad_scope_and_session_filters_are_named(tmp_path):
    with pytest.raises(ValueError, match=r"reuse_scope must be one of \('session', 'store'\)"):
        RecordingTeacher(FixedRater(1), tmp_path / "l.sqlite", "a", reuse_scope="run")
    with LabelStore(tmp_path / "l.sqlite") as store, pytest.raises(
            ValueError, match="session must be a str, None or ANY_SESSION, got int"):
        store.answers(session=3)


def test_the_page_records_an_answer_in_the_session_that_posted_its_query(tmp_path):
    from oracles.human.queue import StoreQueue

    with LabelStore(tmp_path / "labels.sqlite") as store:
        posted, loose = _query(0), _query(1)
        store.add_query(posted, session="run-a")
        queue = StoreQueue(store)
        queue.record(posted, RatingAnswer(4), "human:alice")
        queue.record(loose, RatingAnswer(2), "human:alice")  # not posted by any run
        assert [(a.query_id, a.session) for a in store.answers()] == [
            (posted.query_id, "run-a"), (loose.query_id, None)]
        assert store.query_session(posted.query_id) == "run-a"
        with pytest.raises(Exception, match="holds no query with id 'nope'"):
            store.query_session("nope")
