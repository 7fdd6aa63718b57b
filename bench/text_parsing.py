"""Benchmark: the offline text parser one sentence at a time against spaCy's batched pipe.

Run: ``nice python bench/text_parsing.py [--n 300] [--batch-size 64]
[--csv bench/results/text_parsing.csv]``.

Sentences: ``MultiObjectiveTeacher``'s explanations of random MO-ButtonPress and SocialNav
comparisons (the text the ``reward_learning`` and ``mosaic`` runs parse). Both paths run in
this process on the same sentences, after one warm-up parse (spaCy's load is not timed), and
their results are checked equal. Prints and writes ms per sentence and the speed-up
``OfflineParser.parse_many`` gives over a loop of ``OfflineParser.parse``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def _sentences(env_id: str, weights: list[float], n: int, seed: int) -> list[str]:
    from agents.common.text import features_for_env
    from oracles import MultiObjectiveTeacher
    from oracles.context import VECTOR_REWARDS_KEY
    from oracles.queries import Comparison

    features = features_for_env(env_id)
    teacher = MultiObjectiveTeacher(weights, features, seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        segment = rng.normal(size=(2, 25, 4)).astype(np.float32)
        vector = rng.normal(size=(2, 25, len(features)))
        answer = teacher.compare(Comparison(segment[0], segment[1], features=features,
                                            context={VECTOR_REWARDS_KEY: vector.tolist()}))
        if answer.text:
            out.append(answer.text)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=300, help="sentences per task")
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--csv", type=Path, default=None)
    args = parser.parse_args()

    import torch

    from agents.common.text import OfflineParser, features_for_env

    torch.set_num_threads(1)
    tasks = {"prefenvs/MO-ButtonPress-v0": [0.6, 0.3, 0.1],
             "prefenvs/SocialNav-v0": [0.3, 0.3, 0.2, 0.1, 0.1]}
    text_parser = OfflineParser()
    rows = []
    print("| task | sentences | parse ms | parse_many ms | speed-up | same results |")
    print("|---|---|---|---|---|---|")
    for env_id, weights in tasks.items():
        features = features_for_env(env_id)
        texts = _sentences(env_id, weights, args.n, seed=0)
        text_parser.parse(texts[0], features)  # spaCy's load, not timed
        start = time.perf_counter()
        one = [text_parser.parse(t, features) for t in texts]
        loop = time.perf_counter() - start
        start = time.perf_counter()
        many = text_parser.parse_many(texts, features, batch_size=args.batch_size)
        batched = time.perf_counter() - start
        row = {"task": env_id, "sentences": len(texts),
               "parse_ms": round(1e3 * loop / len(texts), 2),
               "parse_many_ms": round(1e3 * batched / len(texts), 2),
               "speedup": round(loop / batched, 2), "same": one == many}
        rows.append(row)
        print("| " + " | ".join(str(v) for v in row.values()) + " |")
    if args.csv is not None:
        from prefenvs.experiments.runs import write_csv

        args.csv.parent.mkdir(parents=True, exist_ok=True)
        write_csv(args.csv, rows)


if __name__ == "__main__":
    main()
