"""rgb_array rendering: frames, and the drawing's geometry against Fig. 1."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import slope_env  # noqa: F401


@pytest.fixture(scope="module")
def env():
    e = gym.make("SlopeTraction-v0", render_mode="rgb_array")
    e.reset(seed=0, options={"slope": math.pi / 36, "slip_ratio": 0.2,
                             "eccentricity": 0.1, "hook_height": 20.0})
    yield e
    e.close()


def test_frame_is_an_rgb_image(env):
    frame = env.render()
    assert frame.shape == (480, 720, 3) and frame.dtype == np.uint8
    assert frame.std() > 20  # not blank
    env.step(np.array([1.0, 1.0], np.float32))
    assert not np.array_equal(frame, env.render())  # the picture follows the state


def test_geometry_follows_sinkages_eccentricity_and_hook(env):
    u = env.unwrapped
    env.render()
    state = u._last
    info = state["info"]
    geo = u._renderer.geometry(state)
    v = u.setup.model.vehicle
    n, axle, w = geo["n"], geo["u"], geo["w"]
    # wheel centres sit R - s above the terrain surface (the surface passes through 0)
    assert geo["rear_axle"] @ n == pytest.approx(v.rear_radius - info["rear_sinkage"])
    assert geo["front_axle"] @ n == pytest.approx(v.front_radius - info["front_sinkage"])
    assert np.linalg.norm(geo["front_axle"] - geo["rear_axle"]) == pytest.approx(v.wheelbase)
    rel_g = geo["cg"] - geo["rear_axle"]
    assert rel_g @ axle == pytest.approx(v.wheelbase / 2 - info["eccentricity"] * v.wheelbase)
    assert rel_g @ w == pytest.approx(v.cg_height)
    rel_f = geo["hook"] - geo["rear_axle"]
    assert rel_f @ axle == pytest.approx(-(v.hitch_distance - v.wheelbase / 2))
    assert rel_f @ w == pytest.approx(info["hook_height"])
    # the axle line is inclined to the terrain by theta_t, sin = (s_r - s_f) / D
    sin_t = (info["rear_sinkage"] - info["front_sinkage"]) / v.wheelbase
    assert axle @ n == pytest.approx(sin_t)


def test_render_without_mode_warns_and_vector_render_gives_frames():
    plain = gym.make("SlopeTraction-v0").unwrapped
    plain.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert plain.render() is None
    vec = gym.make_vec("SlopeTraction-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       render_mode="rgb_array")
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (480, 720, 3)
    vec.close()
