"""physics.model_cache: a worker compiles each model once and hands every run its own copy."""

import numpy as np

from legsim.app.scenarios import load_config
from legsim.physics.model.cache import ModelCache
from legsim.sim.rig import assemble, model_key
from legsim.sim.loop import run


def test_each_run_gets_a_private_copy_of_one_compiled_model():
    _, cfg = load_config("default", [], 0, 0.05)
    cache = ModelCache()
    first, second = assemble(cfg, cache).plant.model, assemble(cfg, cache).plant.model
    assert (cache.builds, cache.hits) == (1, 1) and first is not second
    first.dof_damping[:] = 123.0  # what joint friction does while a run steps
    assert not np.any(assemble(cfg, cache).plant.model.dof_damping == 123.0)
    _, sloped = load_config("default", ["terrain.slope_deg=5"], 0, 0.05)
    assert model_key(sloped) != model_key(cfg)
    assemble(sloped, cache)
    assert cache.builds == 2


def test_a_cached_model_runs_bit_for_bit_like_a_fresh_one():
    _, cfg = load_config("default", [], 3, 0.2)
    cache = ModelCache()
    fresh = run(cfg, np.random.default_rng(3)).columns
    run(cfg, np.random.default_rng(3), models=cache)  # fills the cache and dirties its copy
    cached = run(cfg, np.random.default_rng(3), models=cache).columns
    assert cache.hits == 1
    assert all(np.array_equal(fresh[k], cached[k], equal_nan=True) for k in fresh)
