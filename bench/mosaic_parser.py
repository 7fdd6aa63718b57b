"""Offline text parser on the hand-written held-out sets vs a keyword baseline.

Cases (rows of the report), each a file and a naming of its objectives
(:func:`agents.common.text.evaluate.load_labelled`):

- ``social+mw (env names)``: ``heldout_feedback.txt`` (SocialNav, Meta-world, MuJoCo) under the
  envs' own objective names: the set the rules were written for (tuned on ``dev_feedback.txt``);
- ``social (seed names)``: its SocialNav sentences under the paper's names (goal distance,
  distance to human, speed, distance to wall);
- ``driving (keys)`` / ``(env names)`` / ``(plain words)``: ``heldout_driving.txt``, a driving
  task no lexicon covers, written before the generic lexicon builder and never tuned on (the
  builder was tuned on ``dev_unseen.txt``), under short keys (lane, gap, fuel, time,
  comfort), identifier-style env names (lane_keeping, headway, fuel_use, travel_time,
  smoothness) and a user's plain words (lane keeping, distance to other cars, fuel, time,
  comfort).

The baseline, measured in the same run, names every feature whose keyword or value word occurs
anywhere in the text, attributes it to the first segment mentioned, says "liked" and "high", and
reads no preference: what a parser without clauses, negation or comparatives gets. Prints
per-field accuracy per case and the time per sentence.

    python bench/mosaic_parser.py [--similarity minilm] [--dev]
                                  [--csv bench/results/mosaic_parser.csv]

``--csv`` also writes the table: one row per case and parser, the fields' accuracies and the
milliseconds per sentence.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

from agents.common.text import FeedbackRecord, OfflineParser, ParsedFeedback
from agents.common.text.evaluate import evaluate_parser, load_labelled
from agents.common.text.lexicon import lexicon_for

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests/agents/text/data"
HELDOUT = (("social+mw (env names)", "heldout_feedback.txt", None),
           ("social (seed names)", "heldout_feedback.txt", "seed"),
           ("driving (keys)", "heldout_driving.txt", None),
           ("driving (env names)", "heldout_driving.txt", "own"),
           ("driving (plain words)", "heldout_driving.txt", "plain"))
DEV = (("dev social+mw", "dev_feedback.txt", None),
       ("dev social (seed names)", "dev_feedback.txt", "seed"),
       ("dev unseen (keys)", "dev_unseen.txt", None),
       ("dev unseen (env names)", "dev_unseen.txt", "own"),
       ("dev unseen (plain words)", "dev_unseen.txt", "plain"))
FIELDS = ("feature_alt_f1", "sentiment", "value", "alternative", "preference", "record_exact")


class KeywordBaseline:
    def parse(self, text: str, features: tuple[str, ...]) -> ParsedFeedback:
        words = re.findall(r"[a-z]+", text.lower())
        joined = " " + " ".join(words) + " "
        alt = 1 if re.search(r"\b(B|second|latter|2)\b", text) and not re.search(
            r"\b(A|first|former|1)\b", text) else 0
        recs = []
        for name, lex in lexicon_for(features).items():
            if any(f" {w} " in joined for w in (*lex.keywords, *lex.high, *lex.low)):
                recs.append(FeedbackRecord(name, alt, 1, "high", 1.0, text))
        return ParsedFeedback(None, tuple(recs), "keywords")


def measure(cases: tuple[tuple[str, str, str | None], ...] = HELDOUT, similarity: str = "none"
            ) -> list[dict]:
    """One row per case and parser (keywords, offline): each field's accuracy, ms per sentence."""
    ours = OfflineParser(similarity=similarity)
    rows = []
    for label, file, naming in cases:
        data = load_labelled(DATA / file, naming)
        for name, parser in (("keywords", KeywordBaseline()), ("offline", ours)):
            parser.parse("warm up", data[0].features)
            start = time.perf_counter()
            res = evaluate_parser(parser, data)
            ms = 1000 * (time.perf_counter() - start) / len(data)
            rows.append({"case": label, "sentences": len(data), "parser": name,
                         **{f: res[f] for f in FIELDS}, "ms_per_sentence": ms})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--similarity", default="none", choices=("none", "minilm"))
    ap.add_argument("--dev", action="store_true", help="measure the dev sets instead")
    ap.add_argument("--csv", type=Path, help="also write the table to this CSV")
    args = ap.parse_args()
    rows = measure(DEV if args.dev else HELDOUT, args.similarity)
    print(f"{'case':26s} {'n':>4s} {'parser':9s} " + " ".join(f"{f[:11]:>11s}" for f in FIELDS)
          + f" {'ms/sent':>8s}")
    for r in rows:
        print(f"{r['case']:26s} {r['sentences']:4d} {r['parser']:9s} "
              + " ".join(f"{r[f]:11.3f}" for f in FIELDS) + f" {r['ms_per_sentence']:8.1f}")
    if args.csv is not None:
        from prefenvs.experiments.runs import write_csv

        args.csv.parent.mkdir(parents=True, exist_ok=True)
        print(f"wrote {write_csv(args.csv, rows)}")


if __name__ == "__main__":
    main()
