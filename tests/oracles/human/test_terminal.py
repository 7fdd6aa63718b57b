"""The terminal teacher, driven through a pseudo-terminal (pexpect) in a learner process."""

import io
import json
import os
import sys

import pexpect
from _human_procs import HERE, REPO

from oracles import ChoiceAnswer, ComparisonAnswer, LabelStore, RatingAnswer


def test_terminal_teacher_through_a_pty(tmp_path):
    store = tmp_path / "labels.sqlite"
    child = pexpect.spawn(
        sys.executable, [str(HERE / "_learner.py"), str(store), "terminal"],
        cwd=str(REPO), env={**os.environ, "PYTHONPATH": str(REPO)}, encoding="utf-8",
        timeout=30,
    )
    child.logfile_read = transcript = io.StringIO()
    try:
        # broad choice: a wrong key is explained, "b" is refused (no back here), then option 3
        child.expect(r"Choice [0-9a-f]{16} \(broad screen\)")
        child.expect(r"\[1-3\] choose  \[o\]")
        child.expect("choice> ")
        child.sendline("9")
        child.expect(r"'9' is not an option: type a number from 1 to 3\r\n")
        child.sendline("b")
        child.expect("'b' is not an option")
        child.sendline("o")  # writes the plot of the options and prints its path
        child.expect(r"clip: (\S+\.png)")
        assert os.path.getsize(child.match.group(1)) > 1000
        child.sendline("3")
        # refined choice with back
        child.expect(r"\(refined screen\)")
        child.expect(r"\[b\] back")
        child.sendline("b")
        # rating: replay the clip, a bad number, then 5 stars
        child.expect(r"\[1-5\] stars")
        child.sendline("o")
        child.expect(r"clip: (\S+rollout\.webm)")
        assert os.path.getsize(child.match.group(1)) > 1000
        child.sendline("0")
        child.expect("type a whole number from 1 to 5")
        child.sendline("5")
        # comparison: equal, with a reason
        child.expect("comparison> ")
        child.sendline("x")
        child.expect("unknown key 'x'")
        child.sendline("=")
        child.expect("reason")
        child.sendline("both too fast")
        child.expect(pexpect.EOF)
        out = transcript.getvalue()
    finally:
        child.close()
    assert child.exitstatus == 0, out
    got = [json.loads(s.split(" ", 2)[2]) for s in out.splitlines() if s.startswith("ANSWER")]
    expected = [
        ChoiceAnswer(2),
        ChoiceAnswer(None, back=True),
        RatingAnswer(5),
        ComparisonAnswer(0.5, text="both too fast"),
    ]
    assert got == [a.to_payload() for a in expected]
    with LabelStore(store, create=False) as db:  # RecordingTeacher committed each answer
        assert [a.answer for a in db.answers()] == expected
        assert db.teachers() == ["human:terminal"]


def test_terminal_asks_segment_ratings_choices_and_rankings(tmp_path):
    from _human_queries import segment_queries

    from oracles import RankingAnswer
    from oracles.human import TerminalTeacher

    rate, pick, order = segment_queries()
    opened = []
    out = io.StringIO()
    teacher = TerminalTeacher(input=io.StringIO("o\n3\no\n4\n2\n2 4 1\n2 4 1 3\n"),
                              output=out, media_root=tmp_path, open_media=opened.append)
    assert teacher.rate(rate) == RatingAnswer(3)
    assert teacher.choose(pick) == ChoiceAnswer(1)
    assert teacher.rank(order) == RankingAnswer(tiers=[[1], [3], [0], [2]])
    text = out.getvalue()
    assert '[1] segment of 20 steps x 3 (clip titled "Option 1")' in text  # as its clip says
    assert "the segment you like best" in text and "order 4 segments" in text
    assert "every option" in text  # the incomplete '2 4 1' was explained and asked again
    assert [p.name for p in opened] == ["rollout.webm", "option0.webm", "option1.webm",
                                        "option2.webm"]
    assert all(p.stat().st_size > 1000 for p in opened)
