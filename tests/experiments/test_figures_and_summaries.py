"""Figures a reader can read (labelled axes, a legend that says what the band is, integer counts)
and summaries that claim only what their n supports."""

import math

import numpy as np
import pytest

from prefenvs.experiments.option_study import figures as option_figures
from prefenvs.experiments.plotting import band_note, check_labelled, integer_ticks, mean_band
from prefenvs.experiments.runs import pyplot
from prefenvs.experiments.stats import (
    compare_samples,
    mean_ci,
    rank_sum_test,
    summarize,
    too_small,
    with_ci,
)


def test_no_interval_or_test_below_three_samples():
    assert math.isnan(mean_ci(np.array([1.0, 2.0]))[1])
    assert np.isfinite(mean_ci(np.array([1.0, 2.0, 4.0]))[1])
    assert math.isnan(summarize([1.0, 2.0])[3]) and summarize([1.0, 2.0])[2] > 0  # SD kept
    assert all(math.isnan(v) for v in compare_samples([1.0, 2.0], [3.0, 4.0, 5.0]))
    assert all(math.isnan(v) for v in rank_sum_test([1.0, 2.0], [3.0, 4.0]))
    assert with_ci(0.5, math.nan, 2) == "0.5 (n = 2 < 3: no CI)"
    assert with_ci(0.5, 0.125, 5) == "0.5 ± 0.125"
    assert too_small(2, "users") == "users = 2 < 3: too few for a CI or test"


def test_band_notes_say_what_the_band_is():
    assert band_note(5) == "mean of 5 seeds; band = 95 % CI"
    assert band_note([3, 5], unit="users") == "mean of 3-5 users; band = 95 % CI"
    assert band_note(2) == "mean of 2 seeds; no band (n < 3)"
    assert band_note([2, 4]) == "mean of 2-4 seeds; band = 95 % CI (none where n < 3)"
    assert band_note(4, what="bars", level=0.9) == "mean of 4 seeds; bars = 90 % CI"


def test_mean_band_draws_the_ci_only_from_three_samples():
    fig, ax = pyplot().subplots()
    x = np.arange(4)
    samples = np.array([[0.0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]])
    line = mean_band(ax, x, samples, "three")
    np.testing.assert_allclose(line.get_ydata(), [1, 2, 3, 4])
    (band,) = ax.collections
    half = mean_ci(samples)[1]
    top = band.get_paths()[0].vertices[:, 1].max()
    assert top == pytest.approx(4 + half[-1])
    mean_band(ax, x, samples[:2], "two")
    assert len(ax.collections) == 1  # two seeds: no band
    pyplot().close(fig)


def test_integer_ticks_and_the_labelled_axes_check():
    fig, (a, b) = pyplot().subplots(1, 2)
    a.plot([1, 2, 3], [0.1, 0.2, 0.3])
    b.plot([1, 2, 3], [0.1, 0.2, 0.3])
    a.set_xlabel("queries")
    a.set_ylabel("return")
    b.set_title("unlabelled")
    integer_ticks(a)
    fig.canvas.draw()
    ticks = [t for t in a.get_xticks() if 1 <= t <= 3]
    assert ticks and all(float(t).is_integer() for t in ticks)
    assert check_labelled(fig) == ["unlabelled"]
    pyplot().close(fig)


def _capture(monkeypatch, module):
    figs = []

    def save(fig, path, **kw):
        figs.append(fig)
        fig.savefig(path)
        return path

    monkeypatch.setattr(module, "save_figure", save)
    return figs


def test_recovery_figure_labels_every_panel_and_its_band(monkeypatch, tmp_path):
    rng = np.random.default_rng(0)
    res = {k: rng.uniform(0, 1, (4, 5)) for k in ("error", "error_front", "regret")}
    figs = _capture(monkeypatch, option_figures)
    option_figures.plot_recovery({("uniform", 0.05): {"paper": res, "infogain": res}},
                                 tmp_path / "recovery.png")
    (fig,) = figs
    assert check_labelled(fig) == []
    for ax in fig.axes:
        assert ax.get_legend().get_title().get_text() == "mean of 4 users; band = 95 % CI"
        ticks = [t for t in ax.get_xticks() if 1 <= t <= 5]
        assert all(float(t).is_integer() for t in ticks)


def test_session_figure_names_the_reproductions_axes(monkeypatch, tmp_path, small_demo,
                                                      small_front):
    from prefenvs.elmap.front import pareto_front
    from prefenvs.experiments.option_study import ExecutionRecord

    front = pareto_front(small_demo, **small_front)
    records = [ExecutionRecord(task="reach", execution=e + 1, executed=e,
                               executed_point=front.preference[e],
                               estimate=np.full(3, 0.1 * e), shown=[np.arange(3)])
               for e in range(2)]
    figs = _capture(monkeypatch, option_figures)
    option_figures.plot_session(front, records, np.array([0.2, 0.3, 0.4]),
                                tmp_path / "session.png")
    assert check_labelled(figs[0]) == []
    reproductions = figs[0].axes[1]
    assert [reproductions.get_xlabel(), reproductions.get_ylabel(),
            reproductions.get_zlabel()] == ["x [m]", "y [m]", "z [m]"]


def test_pebble_summary_has_a_success_column_only_with_success(tmp_path):
    from prefenvs.experiments.pebble import PebbleConfig, _write_summary

    config = PebbleConfig()
    base = {"seed": 0, "labeled_feedback": 10, "feedback": 10, "seconds": 5.0,
            "reward_dtype": "float32"}

    def summary(success):
        row = {"timestep": 100, "eval_return": -500.0, "success_rate": success}
        _write_summary(config, [{**base, "rows": [row]}], tmp_path / "summary.md")
        return (tmp_path / "summary.md").read_text()

    without = summary(float("nan"))
    assert "success" not in without and "nan" not in without
    assert "| pebble | 0 | -500.0 | 10 | 10 | 5 |" in without
    with_success = summary(0.75)
    assert "final success rate" in with_success and "| -500.0 | 0.75 | 10 |" in with_success


def test_validation_summary_counts_people_and_tests_only_from_three_rankings():
    from prefenvs.experiments.option_study.validation import rank_statistics, validation_markdown

    two = np.array([[1, 2, 3, 4, 5], [2, 1, 3, 4, 5]])
    text = "\n".join(validation_markdown(rank_statistics(two),
                                         "2 rankings per task at the labelling page", 1))
    assert "2 rankings of five reproductions by 1 distinct labeller id." in text
    assert "p =" not in text and "rankings = 2 < 3: too few for a CI or test" in text
    assert "the paper: 8 of 10" in text and "seed" not in text
    many = np.tile(two, (3, 1))
    text = "\n".join(validation_markdown(rank_statistics(many), "simulated", 6))
    assert "Friedman test across roles: p =" in text and "by 6 distinct teacher ids" in text


def test_people_at_the_page_get_the_printed_labeller_and_the_envs_frames(tmp_path):
    from prefenvs.experiments import feedback_kinds as fk

    config = fk.FeedbackKindsConfig(tasks=[{"env_id": "Pendulum-v1"}], answered_by="web",
                                    labeller="ana", workers=1)
    store = tmp_path / "labels.sqlite"
    page = fk._people(config, config.tasks[0], store, "s")
    try:
        assert page.url.endswith("&labeller=ana")
        assert page.render.renders and page.render.names[0] == "cos θ"
    finally:
        fk._PAGES.pop(str(store)).close()
    unnamed = fk.FeedbackKindsConfig(tasks=[{"env_id": "Pendulum-v1"}], answered_by="web")
    page = fk._people(unnamed, unnamed.tasks[0], store, "s")
    try:
        assert "labeller=" not in page.url  # the page asks for the id
    finally:
        fk._PAGES.pop(str(store)).close()
    with pytest.raises(ValueError, match="labeller must be"):
        fk.FeedbackKindsConfig(tasks=[{"env_id": "Pendulum-v1"}], answered_by="web",
                               labeller="a b")


def test_front_and_validation_figures_label_every_panel(monkeypatch, tmp_path, small_demo,
                                                       small_front):
    from prefenvs.elmap import figures
    from prefenvs.elmap.front import pareto_front
    from prefenvs.experiments.option_study import validation as validation_study

    figs = []
    real_save = figures._save
    monkeypatch.setattr(figures, "_save", lambda fig, path: (figs.append(fig),
                                                             real_save(fig, path))[1])
    front = pareto_front(small_demo, **small_front)
    figures.write_front_figures(front, tmp_path)
    assert len(figs) >= 3
    assert [check_labelled(f) for f in figs] == [[]] * len(figs)
    vfigs = _capture(monkeypatch, validation_study)
    validation_study.plot_ranks(np.array([[1, 2, 3, 4, 5]] * 3), tmp_path / "ranks.png")
    assert check_labelled(vfigs[0]) == []
