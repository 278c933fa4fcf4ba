"""Rendering, headless (MUJOCO_GL=egl is set in conftest): the eye camera shows the target
where error1/error2 say, the external camera frames the robot, depth works."""

import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401

SIZE = 240


def _red_centroid(image):
    red = (image[..., 0] > 150) & (image[..., 1] < 90) & (image[..., 2] < 90)
    rows, cols = np.nonzero(red)
    assert red.sum() > 5, "target marker not visible"
    return rows.mean(), cols.mean()


def _eye_env():
    return gymnasium.make("Floating3R-v0", render_mode="rgb_array", width=SIZE, height=SIZE)


def _aim(env, e):
    """Reset to the seed's example 1 pose with the target at camera-frame position ``e``."""
    env.reset(options={"scenario": "seed-example-1"})
    unwrapped = env.unwrapped
    site = unwrapped.camera_site_id
    p = unwrapped.data.site_xpos[site].copy()
    r = unwrapped.data.site_xmat[site].reshape(3, 3).copy()
    _, info = env.reset(options={"scenario": "seed-example-1", "target": p + r @ np.asarray(e, float)})
    return info


def test_centred_target_appears_at_the_image_centre():
    env = _eye_env()
    _aim(env, [0.0, 0.0, 20.0])
    image = env.render()
    assert image.shape == (SIZE, SIZE, 3) and image.dtype == np.uint8
    row, col = _red_centroid(image)
    centre = (SIZE - 1) / 2
    assert abs(row - centre) < 0.75 and abs(col - centre) < 0.75
    green = (image[..., 1] > 200) & (image[..., 0] < 50)
    assert green.sum() > 10  # the centre cross is drawn


@pytest.mark.parametrize("e", [(0.2, -0.1, 1.0), (-0.35, 0.25, 1.0), (0.05, 0.3, 1.0)])
def test_off_axis_target_appears_where_the_seed_errors_say(e):
    env = _eye_env()
    info = _aim(env, np.array(e) * 50.0)
    row, col = _red_centroid(env.render())
    fovy = env.unwrapped.model.cam_fovy[env.unwrapped.model.camera("eye").id]
    focal = (SIZE / 2) / math.tan(math.radians(fovy) / 2)
    centre = (SIZE - 1) / 2
    # x4 is image right and y4 image down: column from error1, row from error2.
    assert col == pytest.approx(centre + focal * info["error1"], abs=0.75)
    assert row == pytest.approx(centre + focal * info["error2"], abs=0.75)


def test_target_behind_the_camera_is_not_in_the_eye_image():
    env = _eye_env()
    _aim(env, [0.0, 0.0, -20.0])
    image = env.render()
    red = (image[..., 0] > 150) & (image[..., 1] < 90) & (image[..., 2] < 90)
    assert red.sum() == 0


def test_external_camera_and_depth():
    env = gymnasium.make("Floating3R-v0", render_mode="rgb_array", camera_name="external", width=160, height=120)
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (120, 160, 3)
    assert image.std() > 5  # the robot is in view, not an empty frame
    depth_env = gymnasium.make("Floating3R-v0", render_mode="depth_array", camera_name="external",
                               width=160, height=120)
    depth_env.reset(seed=0)
    depth = depth_env.render()
    assert depth.shape == (120, 160) and np.isfinite(depth).all()
    assert depth.min() < depth.max()
