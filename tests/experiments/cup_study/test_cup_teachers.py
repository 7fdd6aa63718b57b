import csv
import math

import numpy as np
import pytest

from oracles import LabelStore
from oracles.queries import Comparison, ComparisonAnswer, Rating, RatingAnswer
from prefenvs.experiments.cup_study.teachers import COLUMNS, main, teacher_agreement

SEG = np.zeros((4, 3))


def _roll(cost: float, hit: bool, index: int) -> dict:
    return {"cost": cost, "hit": hit, "rollout": index}


def _comparisons(path):
    # (first cost, first hit, second cost, second hit, mu)
    pairs = [(0.05, False, 0.08, False, 0.0),   # two misses, the lower cost preferred
             (0.05, False, 0.02, False, 0.0),   # two misses, the higher cost preferred
             (0.04, False, 0.041, False, 0.5),  # two misses, "equal"
             (0.01, True, 0.005, False, 0.0),   # the hit preferred over a closer miss
             (0.02, False, 0.01, True, 0.0),    # the miss preferred over the hit
             (0.01, True, 0.02, True, 1.0),     # two hits
             (0.03, False, 0.06, False, None)]  # skipped: not counted
    with LabelStore(path) as store:
        for i, (c0, h0, c1, h1, mu) in enumerate(pairs):
            q = Comparison(SEG + i, SEG - i, context={"pair": i, "first": _roll(c0, h0, 2 * i),
                                                      "second": _roll(c1, h1, 2 * i + 1)})
            store.record_answer(q, ComparisonAnswer(mu), "sim")


def _ratings(path):
    batches = [[(0.01, True, 5), (0.03, False, 4), (0.05, False, 4), (0.07, False, 1)],
               [(0.02, False, 3), (0.04, False, 3), (0.06, False, 3)],
               [(0.01, True, 2), (0.02, False, 5)]]
    with LabelStore(path) as store:
        i = 0
        for b, batch in enumerate(batches):
            for cost, hit, stars in batch:
                q = Rating(SEG + i, context=_roll(cost, hit, i) | {"batch": b}, scale=(1, 5))
                store.record_answer(q, RatingAnswer(stars), "sim")
                i += 1


def _kendall_tau_b(x, y):
    """Kendall's tau-b by counting every pair (independent of scipy)."""
    conc = disc = tx = ty = 0
    for i in range(len(x)):
        for j in range(i + 1, len(x)):
            dx, dy = np.sign(x[i] - x[j]), np.sign(y[i] - y[j])
            conc += dx * dy > 0
            disc += dx * dy < 0
            tx += dx == 0 and dy != 0
            ty += dy == 0 and dx != 0
    return (conc - disc) / math.sqrt((conc + disc + tx) * (conc + disc + ty))


def test_agreement_counts_each_kind_of_pair_and_batch(tmp_path):
    for name in ("preference_00", "absolute_stars_00"):
        (tmp_path / "runs" / name).mkdir(parents=True)
    _comparisons(tmp_path / "runs" / "preference_00" / "labels.sqlite")
    _ratings(tmp_path / "runs" / "absolute_stars_00" / "labels.sqlite")
    rows = {r["condition"]: r for r in teacher_agreement(tmp_path)}
    assert set(rows) == {"preference", "absolute_stars"}
    pref, stars = rows["preference"], rows["absolute_stars"]
    assert pref["kind"] == "comparison" and pref["runs"] == 1 and pref["queries"] == 6
    assert (pref["miss_miss"], pref["hit_miss"], pref["hit_hit"]) == pytest.approx((3 / 6, 2 / 6,
                                                                                     1 / 6))
    assert pref["hit_preferred"] == 0.5 and pref["equal_of_misses"] == pytest.approx(1 / 3)
    assert pref["lower_cost_preferred"] == 0.5
    assert pref["median_cost_gap_m"] == pytest.approx(0.03)
    assert math.isnan(pref["median_kendall_tau"])
    assert stars["kind"] == "rating" and stars["queries"] == 9 and stars["batches"] == 3
    # only the first batch has an order (the second is all ties, the third has 2 ratings)
    tau = _kendall_tau_b([5, 4, 4, 1], [-0.01, -0.03, -0.05, -0.07])
    assert tau == pytest.approx(5 / math.sqrt(30))
    assert stars["median_kendall_tau"] == pytest.approx(tau)
    assert stars["tie_share"] == pytest.approx(np.mean([1 - 3 / 4, 1 - 1 / 3, 0]))
    assert stars["hit_rated_top"] == 0.5  # batch 1: the hit has 5 stars; batch 3: 2 of 5
    assert math.isnan(stars["hit_preferred"])


def test_command_line_writes_the_rows_as_csv(tmp_path, capsys):
    (tmp_path / "runs" / "preference_03").mkdir(parents=True)
    _comparisons(tmp_path / "runs" / "preference_03" / "labels.sqlite")
    assert main([str(tmp_path)]) == 0
    with open(tmp_path / "teacher_agreement.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(COLUMNS) and rows[0]["condition"] == "preference"
    assert float(rows[0]["lower_cost_preferred"]) == 0.5
    assert "lower_cost_preferred=0.5" in capsys.readouterr().out


def test_a_folder_without_label_stores_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="holds no runs/\\*/labels.sqlite"):
        teacher_agreement(tmp_path)
