#!/usr/bin/python3
"""explauto (flowersteam) on this project's toy room: an outside peer
(docs/study.md, "An outside peer: explauto"). Not part of the build: run by
hand with Debian's python3-numpy, python3-scipy and python3-sklearn, against
a work tree of explauto checked out anywhere outside the project:

    /usr/bin/python3 docs/peers/explauto_toy_room.py --explauto DIR \
        --model discretized_progress --runs 10 --steps 10000

The toy room (docs/worlds.md, paper §6) is reproduced here as an explauto
Environment: wheels l, r in [-1, 1], frequency f in [0, 1], sensed distance
d in [0, 1]; f1 = [0, 1/3) moves the toy at random, f2 = [1/3, 2/3) leaves it
still while the robot drives one arc (with the orienting reflex), f3 =
[2/3, 1] puts it at the robot; sensor noise 0.01. Its random numbers come
from numpy, not from this project's Rng: the same dynamics, not the same
draws.

The agent is explauto's parts wired as IAC's loop: each step the interest
model (explauto's, its 'default' configuration) chooses the action (l, r, f);
the forward model (explauto's NonParametric, weighted 5-NN, like this
project's k-NN k = 5) predicts d' from (l, r, f, d); the world answers d';
the forward model learns (l, r, f, d) -> d' and the interest model is
updated with the predicted and the observed (l, r, f, d'), i.e. with the
prediction error as its (in)competence, as explauto's Agent does in motor
babbling. Printed, as JSON: the share of runs with the f3 -> f2 shift (f1
avoided) and its sustained form, the time share per zone after step 500 and
in the 1000-step windows beginning at 0, 2000, 4000, ... (study.md's "per
2000 steps"), mean over the runs (the measures of
docs/experiments.md, the same rules reimplemented here).

Compatibility shims, here and not in explauto: explauto was written for older
Python and numpy (collections.MutableMapping, numpy.float, numpy.int restored
in this process; and
range + range in explauto.utils.config, zip + zip in
explauto.models.dataset, numpy.array(map(...)) in explauto.interest_model.tree), each by shadowing the name in that module alone.
"""
import argparse
import collections
import copy
import collections.abc
import json
import math
import sys

import numpy as np

for _n in ("MutableMapping", "Mapping", "Sequence", "Iterable", "Callable"):
    setattr(collections, _n, getattr(collections.abc, _n))
np.float = float
np.int = int


class ToyRoom:
    """The toy room of docs/worlds.md with its default constants."""

    U, MAX_D, STEP, TURN, NOISE = 1.0 / 3.0, 1.0, 0.25, math.pi / 2, 0.01

    def __init__(self, rng):
        self.rng = rng
        self.true_d = rng.uniform(0, self.MAX_D)
        self.d = self.sense()

    def sense(self):
        return min(max(self.true_d + self.NOISE * self.rng.normal(), 0.0), self.MAX_D)

    def zone(self, f):
        return 0 if f < self.U else (1 if f < (1 + self.U) / 2 else 2)

    def arc(self, l, r):
        v = (l + r) / 2 * self.STEP
        w = (r - l) / 2 * self.TURN
        if abs(w) < 1e-4:
            x, y = v * (1 - w * w / 6), v * (w / 2 - w ** 3 / 24)
        else:
            x, y = v / w * math.sin(w), v / w * (1 - math.cos(w))
        return min(math.hypot(self.true_d - x, y), self.MAX_D)

    def act(self, l, r, f):
        z = self.zone(f)
        if z == 0:
            self.true_d = self.rng.uniform(0, self.MAX_D)
        elif z == 1:
            self.true_d = self.arc(l, r)
        else:
            self.true_d = 0.0
        self.d = self.sense()
        return self.d


def make_environment_class(Environment):
    """The toy room as an explauto Environment: motor (l, r, f), sensory d'."""

    class ToyRoomEnvironment(Environment):
        def __init__(self, rng):
            Environment.__init__(self, [-1, -1, 0], [1, 1, 1], [0], [ToyRoom.MAX_D])
            self.room = ToyRoom(rng)

        def compute_motor_command(self, m):
            return np.clip(m, self.conf.m_mins, self.conf.m_maxs)

        def compute_sensori_effect(self, m):
            return np.array([self.room.act(*m)])

    return ToyRoomEnvironment


def run(ex, model, seed, steps):
    """One run; the zone of every step."""
    np.random.seed(seed)  # explauto's models draw from numpy's global stream
    env = ex["Env"](np.random.default_rng(seed))
    im_cls, im_confs = ex["interest_models"][model]
    conf = copy.deepcopy(im_confs["default"])  # the tree changes its sampling_mode dict
    im = im_cls(env.conf, [0, 1, 2], **conf)
    sm_conf = ex["make_configuration"]([-1, -1, 0, 0], [1, 1, 1, 1], [0], [1])
    sm = ex["NonParametric"](sm_conf, fwd="WNN", inv="NN", k=5, sigma_explo_ratio=0.0)
    zones = []
    for _ in range(steps):
        try:
            m = np.asarray(im.sample(), dtype=float).flatten()
        except ex["ExplautoBootstrapError"]:
            m = np.random.uniform(env.conf.m_mins, env.conf.m_maxs)
        m = env.compute_motor_command(m)
        sm_in = np.hstack((m, [env.room.d]))
        try:
            pred = np.asarray(sm.infer(sm_conf.m_dims, sm_conf.s_dims, sm_in)).flatten()
        except ex["ExplautoBootstrapError"]:
            pred = np.array([ToyRoom.MAX_D / 2])
        zones.append(env.room.zone(m[2]))
        s = env.compute_sensori_effect(m)
        sm.update(sm_in, s)
        im.update(np.hstack((m, pred)), np.hstack((m, s)))
    mode = conf.get("sampling_mode", {}).get("mode")
    return zones, mode


def classify_shift(zones, u=ToyRoom.U, window=500, focus=0.5, f1_ratio=0.75):
    """The f3 -> f2 shift with f1 avoided, and its sustained form: the rule of
    docs/experiments.md (analysis::ClassifyShift), step for step."""
    full = len(zones) // window
    w_shares = [shares(zones, w * window, (w + 1) * window) for w in range(full)]
    first_focus, f1_focused, first_f3, f2_after = None, False, None, None
    for w, sh in enumerate(w_shares):
        for z in range(3):
            if sh[z] < focus:
                continue
            first_focus = z if first_focus is None else first_focus
            f1_focused |= z == 0
            first_f3 = w if z == 2 and first_f3 is None else first_f3
            if z == 1 and first_f3 is not None and f2_after is None:
                f2_after = w
    run = longest = 0
    for w, sh in enumerate(w_shares):
        if first_f3 is None or w <= first_f3:
            continue
        run = run + 1 if sh[1] >= focus else 0
        longest = max(longest, run)
    rest = zones[window:]
    f1_share = rest.count(0) / len(rest) if rest else 0.0
    avoided = not f1_focused and bool(rest) and f1_share < f1_ratio * u
    shift = first_focus == 2 and f2_after is not None and avoided
    return shift, shift and longest >= 2


def every_other_window(zones, width=1000):
    """study.md's "per 2000 steps": the shares of the 1000-step windows that
    begin at 0, 2000, 4000, ..."""
    return [shares(zones, b, b + width) for b in range(0, len(zones), 2 * width)]


def shares(zones, begin, end):
    part = zones[begin:end]
    return [part.count(z) / len(part) for z in range(3)] if part else [math.nan] * 3


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--explauto", required=True, help="a work tree of explauto")
    p.add_argument("--model", required=True, choices=["discretized_progress", "tree", "random"])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--steps", type=int, default=10000)
    p.add_argument("--seed", type=int, default=1, help="first seed")
    p.add_argument("--zones", help="also write every run's zone per step here (a line a run)")
    a = p.parse_args()
    sys.path.insert(0, a.explauto)
    from explauto.environment.environment import Environment
    from explauto.exceptions import ExplautoBootstrapError
    from explauto.interest_model import interest_models
    from explauto.sensorimotor_model.non_parametric import NonParametric
    import explauto.interest_model.tree
    import explauto.models.dataset
    import explauto.utils.config
    from explauto.utils.config import make_configuration

    # explauto's configuration adds two ranges (Python 2): lists there.
    explauto.utils.config.range = lambda *r: list(range(*r))
    # Its data set adds two zips (Python 2): lists there too.
    explauto.models.dataset.zip = lambda *z: list(zip(*z))
    # Its tree makes arrays of maps (Python 2): lists there.
    explauto.interest_model.tree.map = lambda *f: list(map(*f))

    ex = dict(Env=make_environment_class(Environment), interest_models=interest_models,
              NonParametric=NonParametric, make_configuration=make_configuration,
              ExplautoBootstrapError=ExplautoBootstrapError)
    after, windows, modes, shifts, all_zones = [], [], [], [], []
    for i in range(a.runs):
        z, mode = run(ex, a.model, a.seed + i, a.steps)
        modes.append(mode)
        shifts.append(classify_shift(z))
        all_zones.append(z)
        after.append(shares(z, 500, a.steps))
        windows.append(every_other_window(z))
        print(f"run {i + 1}/{a.runs}: f1/f2/f3 after 500 = "
              + "/".join(f"{x:.2f}" for x in after[-1]), file=sys.stderr)
    conf = {k: getattr(v, "__name__", v) for k, v in interest_models[a.model][1]["default"].items()}
    out = {"model": a.model, "config": conf, "sampling_mode_at_the_end": modes,
           "runs": a.runs, "steps": a.steps, "first_seed": a.seed,
           "shift_share": float(np.mean([x[0] for x in shifts])),
           "sustained_shift_share": float(np.mean([x[1] for x in shifts])),
           "zone_share_after_500": np.mean(after, axis=0).tolist(),
           "zone_share_per_1000_steps_every_other": np.mean(windows, axis=0).tolist()}
    print(json.dumps(out, default=str))
    if a.zones:
        np.savetxt(a.zones, np.array(all_zones, dtype=int), fmt="%d", delimiter="")


if __name__ == "__main__":
    main()
