"""The path-following motions' command tables are exactly the step-by-step numbers: the
executor computes a whole motion's commands at once (`_commands`), and what MuJoCo is commanded
must not move by a rounding against the one-at-a-time reference (`_Arc.at`, `_smoothstep`)."""

import numpy as np

from picksim.sim.episode.approach import _Arc, _commands, _smoothstep, path_samples


def _paths(rng: np.random.Generator):
    for n in (1, 2, 3, 7, 30):
        yield np.cumsum(rng.normal(0.0, 0.05, (n, 9)), axis=0)
    repeated = np.cumsum(rng.normal(0.0, 0.05, (6, 9)), axis=0)
    repeated[3] = repeated[2]  # a zero-length segment inside the path
    yield repeated
    yield np.zeros((4, 9))  # a path of no length


def test_at_many_is_at_bit_for_bit():
    rng = np.random.default_rng(5)
    for path in _paths(rng):
        arc = _Arc(path)
        s = np.concatenate([rng.uniform(-0.2, 1.2, 200), [0.0, 1.0], arc.cum / max(arc.length, 1)])
        many = arc.at_many(s)
        one = np.array([arc.at(float(x)) for x in s])
        assert many.shape == (len(s), path.shape[1])
        assert np.array_equal(many, one)


def test_commands_are_the_step_by_step_commands():
    rng = np.random.default_rng(6)
    dt = 0.004
    for path in _paths(rng):
        arc = _Arc(path)
        for s0, s1, dur in ((0.0, 1.0, 0.7), (0.25, 0.9, 0.31), (1.0, 0.0, 1.234)):
            n = int(np.ceil(dur / dt)) + 50
            now, ahead = _commands(arc, s0, s1, dur, dt, n)
            for k in range(1, n + 1):
                t = k * dt
                assert np.array_equal(now[k - 1], arc.at(s0 + (s1 - s0) * _smoothstep(t / dur)))
                ref = arc.at(s0 + (s1 - s0) * _smoothstep((t + dt) / dur))
                assert np.array_equal(ahead[k - 1], ref)


def test_path_samples_run_from_start_to_end_along_the_path():
    path = np.array([[0.0] * 9, [1.0] * 9, [1.0, 3.0] + [1.0] * 7])
    samples = path_samples(path, 0.0, 1.0, 4)
    assert np.allclose(samples[0], path[0]) and np.allclose(samples[-1], path[-1])
    # the max-norm length is 1 + 2 = 3: a third of the way is the middle waypoint
    assert np.allclose(path_samples(path, 1 / 3, 1 / 3, 1)[0], path[1])
