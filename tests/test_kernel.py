"""The compiled step kernel (f3r_env/_kernel.c) against the Python kernel that defines it.

The two run the same physics (the same MuJoCo functions); they must give the same float32
observations, the same health verdicts and the same quantities to a few units in the last place
(Python's ``math.hypot`` and C's ``hypot`` round differently), so the same rewards and ``info``.
"""

import math
import shutil
import sysconfig

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401
from f3r_env.env import Floating3REnv
from f3r_env.kernel import QUANTITIES, compiled_kernel_error, make_kernel

COMPILED = compiled_kernel_error() is None
needs_compiled = pytest.mark.skipif(not COMPILED, reason=f"compiled kernel unavailable: {compiled_kernel_error()}")
MAX_ULP = 8  # quantities: relative differences of a few ulp from the norms


def _has_c_compiler() -> bool:
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    return shutil.which(compiler) is not None


@pytest.mark.skipif(not _has_c_compiler(), reason="no C compiler here: the package installs without the kernel")
def test_the_compiled_kernel_is_built_where_a_compiler_is_present():
    assert COMPILED, compiled_kernel_error()
    assert gymnasium.make("Floating3R-v0").unwrapped.kernel_name == "compiled"


def test_kernel_keyword_is_checked():
    with pytest.raises(ValueError, match="kernel must be one of"):
        Floating3REnv(kernel="fast")
    assert Floating3REnv(kernel="python").kernel_name == "python"


def test_compiled_kernel_unavailable_is_a_clear_error(monkeypatch):
    import f3r_env.kernel as kernel

    monkeypatch.setattr(kernel, "compiled_kernel_error", lambda: "not built (test)")
    env = Floating3REnv(kernel="python")
    with pytest.raises(ValueError, match="kernel='compiled' is not available: not built"):
        make_kernel("compiled", env.model, env.data, 4, env.camera_site_id, env._target_state, env._observation,
                    env._latest)
    assert make_kernel("auto", env.model, env.data, 4, env.camera_site_id, env._target_state, env._observation,
                       env._latest).name == "python"


def _assert_same_quantities(a, b):
    assert len(a) == len(b) == len(QUANTITIES)
    for name, x, y in zip(QUANTITIES, a, b):
        assert math.isfinite(x) == math.isfinite(y), name
        if math.isnan(x) or math.isnan(y):
            assert math.isnan(x) and math.isnan(y), (name, x, y)
        elif x != y:
            assert abs(x - y) <= MAX_ULP * np.spacing(max(abs(x), abs(y))), (name, x, y)


def _assert_same_step(result_c, result_p):
    obs_c, reward_c, terminated_c, truncated_c, info_c = result_c
    obs_p, reward_p, terminated_p, truncated_p, info_p = result_p
    np.testing.assert_array_max_ulp(obs_c, obs_p, maxulp=1)  # float32; equal in practice
    assert (terminated_c, truncated_c) == (terminated_p, truncated_p)
    assert info_c.keys() == info_p.keys()
    assert reward_c == pytest.approx(reward_p, rel=1e-13, abs=1e-300)
    for key, value in info_c.items():
        if isinstance(value, np.ndarray):
            np.testing.assert_allclose(value, info_p[key], rtol=1e-14, atol=0)
        elif isinstance(value, float):
            assert value == pytest.approx(info_p[key], rel=1e-13, abs=1e-300), key
        else:
            assert value == info_p[key], key


def _twins(**kwargs):
    return (gymnasium.make("Floating3R-v0", kernel="compiled", **kwargs),
            gymnasium.make("Floating3R-v0", kernel="python", **kwargs))


@needs_compiled
@pytest.mark.parametrize("motion", ["static", "linear", "circular"])
def test_compiled_and_python_kernels_agree_along_episodes(motion):
    env_c, env_p = _twins(target_motion=motion)
    rng = np.random.default_rng(0)
    for seed in range(6):
        obs_c, info_c = env_c.reset(seed=seed)
        obs_p, info_p = env_p.reset(seed=seed)
        np.testing.assert_array_max_ulp(obs_c, obs_p, maxulp=1)
        for _ in range(120):
            action = rng.uniform(-1.2, 1.2, 3).astype(np.float32)  # clipping included
            _assert_same_step(env_c.step(action), env_p.step(action))
        np.testing.assert_array_equal(env_c.unwrapped.data.qpos, env_p.unwrapped.data.qpos)  # the same physics


EDGE_TARGETS = {  # e in the camera frame at the reset, m
    "centred": (0.0, 0.0, 3.0),
    "at the optical centre": (0.0, 0.0, 0.0),
    "in the focal plane": (2.0, 0.0, 0.0),
    "straight behind": (0.0, 0.0, -4.0),
    "1 mm away": (1e-3, 0.0, 0.0),
    "1e6 m away": (1e6 * math.sin(0.5), 0.0, 1e6 * math.cos(0.5)),
    "1e200 m away": (1e200, -1e200, 1e200),
}


@needs_compiled
@pytest.mark.parametrize("name", list(EDGE_TARGETS))
def test_kernels_agree_on_edge_case_targets(name):
    envs = [Floating3REnv(kernel="compiled"), Floating3REnv(kernel="python")]
    results = []
    for env in envs:
        env.reset(seed=0, options={"initial_state": np.zeros(18)})
        camera = env.data.site_xpos[env.camera_site_id].copy()
        rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3)
        target = camera + rotation @ np.array(EDGE_TARGETS[name])
        reset = env.reset(seed=0, options={"initial_state": np.zeros(18), "target": target})
        results.append((reset, [env.step(np.array([0.3, -0.2, 0.1])) for _ in range(5)]))
    (reset_c, steps_c), (reset_p, steps_p) = results
    np.testing.assert_array_max_ulp(reset_c[0], reset_p[0], maxulp=1)
    for step_c, step_p in zip(steps_c, steps_p):
        _assert_same_step(step_c, step_p)


@needs_compiled
@pytest.mark.parametrize("state", ["huge joint rate", "NaN joint angle"])
def test_kernels_agree_on_unhealthy_states(state):
    """An unhealthy state: both kernels say so (None), give the same quantities and observation
    with observe(True), and keep the same last healthy observation."""
    results = {}
    for kind in ("compiled", "python"):
        env = Floating3REnv(kernel=kind)
        env.reset(seed=1)
        kept = env.step(np.zeros(3))[0]
        if state == "huge joint rate":
            env.data.qvel[6] = 1e7
        else:
            env.data.qpos[8] = np.nan
        assert env._kernel.observe() is None
        healthy, quantities = env._kernel.observe(True)
        assert not healthy
        np.testing.assert_array_equal(env._kernel.observation(), kept)
        results[kind] = (kept, quantities, env._latest.copy())
    (kept_c, quantities_c, latest_c), (kept_p, quantities_p, latest_p) = results["compiled"], results["python"]
    np.testing.assert_array_equal(kept_c, kept_p)
    _assert_same_quantities(quantities_c, quantities_p)
    np.testing.assert_array_max_ulp(latest_c, latest_p, maxulp=1)  # NaN in the same places, too
    if state == "huge joint rate":
        assert latest_c[12] == np.float32(1e7)  # observe(True) writes what it saw


@needs_compiled
def test_a_deep_copy_has_its_own_compiled_kernel_and_buffers():
    import copy
    import gc

    env = gymnasium.make("Floating3R-v0", kernel="compiled")
    env.reset(seed=3)
    action = np.array([0.2, 0.1, -0.4], dtype=np.float32)
    for _ in range(5):
        env.step(action)
    twin = copy.deepcopy(env)
    assert twin.unwrapped.kernel_name == "compiled"
    assert not np.shares_memory(twin.unwrapped._observation, env.unwrapped._observation)
    first, second = env.step(action), twin.step(action)
    np.testing.assert_array_equal(first[0], second[0])
    assert first[1] == second[1]
    del env, first
    gc.collect()
    for _ in range(5):  # the copy's kernel points at the copy's own MjData and buffers
        result = twin.step(action)
    assert np.isfinite(result[0]).all() and not result[2]


@needs_compiled
def test_a_stale_build_of_another_interface_is_refused(monkeypatch):
    from f3r_env import _kernel

    monkeypatch.setattr(_kernel, "INTERFACE", _kernel.INTERFACE + 1)
    assert "another interface" in compiled_kernel_error()
    assert Floating3REnv().kernel_name == "python"  # "auto" falls back
    with pytest.raises(ValueError, match="another interface"):
        Floating3REnv(kernel="compiled")


@needs_compiled
def test_an_uninitialised_compiled_kernel_raises_instead_of_crashing():
    from f3r_env import _kernel

    bare = _kernel.Kernel.__new__(_kernel.Kernel)
    for call in (lambda: bare.step(0.0, 0.0, 0.0), lambda: bare.advance(0.0, 0.0, 0.0), bare.observe):
        with pytest.raises(RuntimeError, match="before __init__"):
            call()


@needs_compiled
def test_envs_stepped_in_threads_match_sequential_runs():
    """The compiled kernel releases the GIL inside mj_step: envs stepped concurrently from threads
    give exactly what they give one after another."""
    from concurrent.futures import ThreadPoolExecutor

    def episode(seed):
        env = gymnasium.make("Floating3R-v0", kernel="compiled")
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        observations = [obs]
        for _ in range(200):
            observations.append(env.step(rng.uniform(-1, 1, 3).astype(np.float32))[0])
        return np.array(observations)

    seeds = list(range(40, 44))
    sequential = [episode(seed) for seed in seeds]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(episode, seeds))
    for a, b in zip(sequential, threaded):
        np.testing.assert_array_equal(a, b)
