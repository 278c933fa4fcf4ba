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



def _env(**kwargs):
    """The unwrapped ``Floating3REnv`` that ``gymnasium.make("Floating3R-v0", **kwargs)`` builds."""
    return gymnasium.make("Floating3R-v0", **kwargs).unwrapped

def test_a_human_render_mode_renders_after_each_step():
    env = _env(render_mode="human")
    calls = []
    env.render = lambda: calls.append(env.data.time)  # no window here: count the calls
    env.reset(seed=0)
    env.step(np.zeros(3))
    env.step(np.zeros(3))
    assert len(calls) == 3 and calls[1] < calls[2]


def _expected_cross(height: int, width: int) -> np.ndarray:
    """The documented cross, pixel by pixel: arms of max(3, min/20) px, a gap of max(2, min/60) px."""
    mask = np.zeros((height, width), bool)
    cy, cx = (height - 1) / 2, (width - 1) / 2
    short = min(height, width)
    arm, gap = max(3, short // 20), max(2, short // 60)
    for r in range(height):
        if gap <= abs(r - cy) <= arm:
            mask[r, int(round(cx))] = True
    for c in range(width):
        if gap <= abs(c - cx) <= arm:
            mask[int(round(cy)), c] = True
    return mask


@pytest.mark.parametrize("size", [(480, 640), (48, 64), (31, 17), (120, 120), (600, 200), (130, 130), (151, 151)])
# (130: an arm of 130 / 20 = 6.5 px would reach the rows 6.5 px from an even image's centre; 151: a gap
# of 151 / 60 = 2.5 px would leave out the rows 2 px from an odd image's centre: the floors decide)
def test_the_image_centre_cross_is_green_where_documented_and_nothing_else(size):
    from f3r_env.env import _mark_image_centre

    image = np.full((*size, 3), 7, np.uint8)
    _mark_image_centre(image)
    mask = _expected_cross(*size)
    np.testing.assert_array_equal(image[mask], np.tile([0, 255, 0], (mask.sum(), 1)))
    np.testing.assert_array_equal(image[~mask], 7)


def test_only_the_eye_cameras_colour_image_gets_the_cross():
    from f3r_env.model import EXTERNAL_CAMERA

    cross = _expected_cross(48, 64)
    eye = _env(render_mode="rgb_array", width=64, height=48)
    eye.reset(seed=0)
    image = eye.render()
    assert np.all(image[cross] == [0, 255, 0])
    external = _env(render_mode="rgb_array", width=64, height=48, camera_name=EXTERNAL_CAMERA)
    external.reset(seed=0)
    assert not np.all(external.render()[cross] == [0, 255, 0])
    depth = _env(render_mode="depth_array", width=64, height=48)
    depth.reset(seed=0)
    assert depth.render().shape == (48, 64)  # a depth image is left as measured


def test_the_external_camera_renders_another_view_than_the_eye():
    from f3r_env.model import EXTERNAL_CAMERA

    images = []
    for name in ("eye", EXTERNAL_CAMERA):
        env = _env(render_mode="rgb_array", width=64, height=48, camera_name=name)
        env.reset(seed=0)
        image = env.render()
        image[_expected_cross(48, 64)] = 0  # the eye view's cross aside
        images.append(image.astype(int))
    assert np.abs(images[0] - images[1]).mean() > 5.0

