"""The simulator's texture tile comes back from its cache as the same bytes it was made as."""

from __future__ import annotations

import numpy as np

from sim_bridge import render


def test_the_cached_texture_tile_is_the_one_made_and_a_damaged_cache_is_made_again(tmp_path, monkeypatch):
    monkeypatch.setenv("LAGR_CACHE", str(tmp_path))
    made = render.baked_texture(11)
    cached = tmp_path / "textures" / f"baked-{render._BAKED_SIZE}-11.npy"
    assert cached.exists() and np.array_equal(np.load(cached), made)
    assert np.array_equal(render.baked_texture(11), render._baked_texture(np.random.default_rng(11)))
    cached.write_bytes(b"not a tile")
    assert np.array_equal(render.baked_texture(11), made) and np.array_equal(np.load(cached), made)
