import numpy as np
import torch

from agents.common.entropy import StateEntropy, knn_distance


def test_knn_matches_brute_force(rng):
    q = rng.normal(size=(7, 3))
    p = rng.normal(size=(50, 3))
    d = np.sqrt(((q[:, None] - p[None]) ** 2).sum(-1))
    for k in (1, 5, 50):
        want = np.sort(d, axis=1)[:, k - 1]
        got = knn_distance(torch.tensor(q), torch.tensor(p), k, chunk_size=8).numpy()
        np.testing.assert_allclose(got, want, rtol=1e-10)


def test_state_entropy_skips_self_and_normalizes(rng):
    p = rng.normal(size=(40, 2)).astype(np.float32)
    ent = StateEntropy(k=3)
    raws = []
    for start in (0, 10, 20):
        q = p[start : start + 10]  # queries that are in the buffer: distance 0 to themselves
        d = np.sqrt(((q[:, None] - p[None]) ** 2).sum(-1))
        raw = np.sort(d, axis=1)[:, 3]  # 3rd neighbour besides itself
        raws.append(raw)
        got = ent(torch.tensor(q), torch.tensor(p)).numpy()
        std = np.concatenate(raws).std()
        np.testing.assert_allclose(got, raw / std, rtol=2e-3)
