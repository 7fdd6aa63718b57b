"""Label by hand in the browser, and train from those labels while you give them.

The script starts the labelling page on the run's label store and a PEBBLE learner (on
Pendulum-v1) whose teacher is a :class:`oracles.human.WebTeacher` on the same store: each
comparison the learner asks is written into the store and waits there, training paused, until
someone answers it on the page. Open the printed URL (its ``?token=`` is the page's secret),
watch the two clips (the pendulum itself, drawn by its ``rgb_array`` rendering), click
left / right / equal; the learner picks the answers up, trains its
reward model on them and goes on. Every answer is in ``labels.sqlite`` (teacher
``human:<labeller>``) before the learner sees it, so the session can be exported
(``prefenvs labels export``) and replayed (``examples/replay_labels.py``).

The same page, standalone, for a learner running elsewhere::

    prefenvs label --store runs/examples/by_hand/labels.sqlite

With ``--smoke`` (CI) no person is needed: a simulated person answers through the page's own
HTTP API, as the page's script does (GET ``/api/next``, POST ``/api/answer/<id>`` with the
token in the ``X-Prefenvs-Token`` header), preferring the pendulum that stays more upright.

    python examples/label_in_browser.py [--smoke] [--out runs/examples/by_hand]
"""

from __future__ import annotations

import json
import logging
import threading
import urllib.request

import gymnasium as gym
import numpy as np
import torch
from _common import parse_args  # examples/_common.py: --smoke and --out

from agents import PEBBLE
from oracles import LabelStore
from oracles.human import WebTeacher, serve
from oracles.human.app import TOKEN_HEADER
from prefenvs.envs.segment_views import SegmentRenderer


def simulated_person(server, store_path, stop: threading.Event) -> None:
    """Answer every open query on the page as a person would: upright pendulums are better.

    A segment row is (cos θ, sin θ, θ', torque): the larger the mean cos θ, the more upright.
    """
    headers = {TOKEN_HEADER: server.token}
    with LabelStore(store_path) as store:
        while not stop.is_set():
            with urllib.request.urlopen(urllib.request.Request(
                    server.base_url + "api/next", headers=headers)) as reply:
                pending = json.load(reply)
            if pending["query_id"] is None:
                stop.wait(0.05)
                continue
            (query,) = [q for q in store.pending() if q.query_id == pending["query_id"]]
            up0, up1 = query.seg0[:, 0].mean(), query.seg1[:, 0].mean()
            mu = 0.5 if abs(up0 - up1) < 1e-3 else float(up1 > up0)  # 1.0: the second
            body = json.dumps({"labeller": "sim", "answer": {"mu": mu}}).encode()
            urllib.request.urlopen(urllib.request.Request(
                server.base_url + f"api/answer/{query.query_id}", data=body, method="POST",
                headers={**headers, "Content-Type": "application/json"})).close()


def main() -> None:
    """Run the example (see the module docstring)."""
    args = parse_args(__doc__.splitlines()[0], "runs/examples/by_hand")
    torch.set_num_threads(1)
    store_path = args.out / "labels.sqlite"
    if args.smoke:
        steps = 300
        settings = dict(learning_starts=50, unsup_steps=50, num_interact=100, reward_batch=3,
                        max_feedback=6, segment_len=20, large_batch=2, reward_hidden=(16,),
                        reward_max_epochs=5, batch_size=32, policy_kwargs={"net_arch": [16]})
    else:  # a person gives 60 labels, 10 at a time, while the learner waits
        steps = 15_000
        settings = dict(learning_starts=1000, unsup_steps=2000, num_interact=2000,
                        reward_batch=10, max_feedback=60, segment_len=50)

    if args.smoke:
        logging.getLogger("werkzeug").setLevel(logging.WARNING)  # no line per request
    server = serve(store_path, port=0)  # any free port on 127.0.0.1
    print(f"labelling page: {server.url}  (open it in a browser; Ctrl-C stops)", flush=True)
    stop = threading.Event()
    if args.smoke:
        person = threading.Thread(target=simulated_person, args=(server, store_path, stop),
                                  daemon=True)
        person.start()
    # the clips are Pendulum's own frames, each observation replayed (SegmentRenderer)
    frames = SegmentRenderer(gym.make("Pendulum-v1", render_mode="rgb_array"))
    teacher = WebTeacher(store_path, timeout=120 if args.smoke else None, poll_interval=0.05,
                         url=server.url, render=frames)
    try:
        model = PEBBLE("MlpPolicy", gym.make("Pendulum-v1"), teacher, seed=0, device="cpu",
                       **settings)
        model.learn(steps, progress_bar=not args.smoke)
    finally:
        stop.set()
        teacher.close()
        frames.close()
        server.shutdown()
    with LabelStore(store_path) as store:
        answers = store.answers()
    print(f"{model.labeled_feedback} labels from the page; teachers in the store: "
          f"{sorted({a.teacher for a in answers})}")
    assert np.isfinite(model.reward_model.predict(np.zeros((1, 4))).sum())


if __name__ == "__main__":
    main()
