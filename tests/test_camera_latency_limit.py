"""A camera latency as long as the episode is refused when the config is built (issue 25): at
5 fps and 100 frames late the first frame would arrive after 20 s, and the 10 s episode would see
none. The message names the frame rate, the latency, the delay and the episode."""

import inspect

import gymnasium
import pytest

import f3r_env
from f3r_env.env import Floating3REnv
from f3r_env.sensing import EPISODE_S, CameraConfig, SensingConfig


def test_the_limit_is_the_registered_episode():
    ctrl_dt = inspect.signature(Floating3REnv.__init__).parameters["ctrl_dt"].default
    assert EPISODE_S == pytest.approx(f3r_env.MAX_EPISODE_STEPS * ctrl_dt) == 10.0
    assert gymnasium.spec(f3r_env.CAMERA_ENV_ID).max_episode_steps == f3r_env.MAX_EPISODE_STEPS


def test_a_latency_longer_than_the_episode_is_refused_naming_the_numbers():
    message = (r"^latency_frames=100 at frame_rate=5 Hz is a delay of 20 s, not shorter than the 10 s episode "
               r"\(f3r_env.MAX_EPISODE_STEPS = 500 steps of 0.02 s\)")
    with pytest.raises(ValueError, match=message):
        CameraConfig(frame_rate=5, latency_frames=100)
    with pytest.raises(ValueError, match=message):  # the env keyword too, when the env is made
        gymnasium.make(f3r_env.ENV_ID, sensing={"camera": {"frame_rate": 5, "latency_frames": 100}})


def test_the_limit_is_exclusive_and_a_frame_per_step_is_always_accepted():
    with pytest.raises(ValueError, match=r"a delay of 10 s"):
        CameraConfig(frame_rate=5.0, latency_frames=50)  # would arrive with the final observation
    assert CameraConfig(frame_rate=5.0, latency_frames=49).latency_frames == 49  # 9.8 s: accepted
    assert CameraConfig(frame_rate=None, latency_frames=100).latency_frames == 100  # 100 of 500 steps


def test_a_delivered_frame_arrives_within_the_episode_at_the_longest_accepted_latency():
    env = gymnasium.make(f3r_env.ENV_ID, max_initial_pointing_error_deg=5.0,
                         sensing=SensingConfig.ideal(camera=CameraConfig.ideal(frame_rate=5.0, latency_frames=49)))
    observation, _ = env.reset(seed=3)
    seen = [observation[0]]
    for _ in range(f3r_env.MAX_EPISODE_STEPS):
        observation, *_ = env.step([0.0, 0.0, 0.0])
        seen.append(observation[0])
    assert seen.index(1.0) == 490  # frame 0, 49 frames of 10 steps late


@pytest.mark.parametrize("randomise, message", [
    ({"camera.frame_rate": (1.0, 30.0)}, r"randomise\['camera.frame_rate'\].*latency_frames=10 at frame_rate=1 Hz"),
    ({"camera.latency_frames": (0, 100)}, r"randomise\['camera.latency_frames'\].*latency_frames=100 at frame_rate=5 Hz"),
    ({"camera.frame_rate": (4.0, 30.0), "camera.latency_frames": (0, 40)},
     r"the slowest frame rate with the longest latency, latency_frames=40 at frame_rate=4 Hz is a delay of 10 s"),
])
def test_a_randomisation_that_can_draw_such_a_latency_is_refused(randomise, message):
    camera = CameraConfig(frame_rate=5.0, latency_frames=10) if len(randomise) == 1 else CameraConfig()
    with pytest.raises(ValueError, match=message):
        SensingConfig(camera=camera, randomise=randomise)
