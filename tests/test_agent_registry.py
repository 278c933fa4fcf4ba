"""The agents' declared protocol (the attributes of agents.base.Agent the benchmark reads) and the
one registry of named agents (agents.registry), with the import paths users already use."""

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from agents import registry
from agents.base import Agent, load_agent
from f3r_bench import config as bench_config


def test_the_base_declares_what_the_benchmark_reads():
    """Every attribute the benchmark reads is declared on the base, with its default."""
    class Bare(Agent):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return observation, state

    bare = Bare()
    assert (bare.name, bare.privileged, bare.learned, bare.reads, bare.uses_model, bare.batched) == \
        ("agent", False, False, None, None, False)


def test_load_agent_refuses_an_object_that_is_not_an_agent():
    with pytest.raises(TypeError, match=r"agents\.base\.Agent \(got SimpleNamespace\)"):
        load_agent("types:SimpleNamespace")


def test_the_named_agents_and_sets_users_type_are_kept():
    assert registry.names() == ["pd", "pointing", "proportional", "ppo", "zoo-torque", "zoo-joint-rate",
                                "zoo-realistic", "predictive", "ppo-v0", "zoo-torque-v0", "zoo-joint-rate-v0"]
    assert bench_config.AGENT_SETS == {"default": ["pd", "pointing", "proportional", "ppo"],
                                       "all": ["pd", "pointing", "proportional", "ppo", "zoo-torque",
                                               "zoo-joint-rate", "zoo-realistic"]}
    assert bench_config.KNOWN_AGENTS == {name: entry.factory for name, entry in registry.NAMED.items()}
    assert bench_config.AGENT_TRACKS == {"agents.zoo:realistic_agent": ("realistic",)}
    assert bench_config.parse_agents(["pd", "zoo-realistic"]) == [("pd", "agents.pd:searching_pd"),
                                                                  ("zoo-realistic", "agents.zoo:realistic_agent")]


@pytest.mark.parametrize("name", list(registry.NAMED))
def test_every_factory_is_importable(name):
    module, _, attribute = registry.factory(name).partition(":")
    assert callable(getattr(importlib.import_module(module), attribute))


@pytest.mark.parametrize("old, new", [("agents.search:searching_pd", "agents.pd:searching_pd"),
                                      ("agents.search:searching_ppo", "agents.zoo:searching_ppo_v0"),
                                      ("agents.search:searching_zoo_torque", "agents.zoo:searching_zoo_torque"),
                                      ("agents.search:searching_zoo_joint_rate", "agents.zoo:searching_zoo_joint_rate")])
def test_the_factories_moved_out_of_agents_search_keep_their_old_import_path(old, new):
    def resolve(spec):
        module, _, attribute = spec.partition(":")
        return getattr(importlib.import_module(module), attribute)

    assert resolve(old) is resolve(new)
    from agents.search import searching_pd  # noqa: F401  (the from-import form too)

    with pytest.raises(AttributeError, match="no attribute 'searching_nothing'"):
        resolve("agents.search:searching_nothing")


def test_agents_search_imports_no_agent_module():
    """The search is imported by the agents; it imports none of them (no pd <-> search cycle)."""
    code = ("import sys, agents.search; print(sorted(m for m in sys.modules if m in "
            "('agents.pd', 'agents.zoo', 'agents.proportional', 'agents.predictive', 'agents.registry')))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


@pytest.mark.parametrize("name, privileged, learned", [("pd", False, False), ("pointing", True, False),
                                                       ("proportional", False, False), ("predictive", False, False)])
def test_the_classical_named_agents_are_built_and_marked(name, privileged, learned):
    agent = registry.make(name)
    assert isinstance(agent, Agent)
    assert (agent.privileged, agent.learned) == (privileged, learned)
    assert agent.reads and agent.uses_model


def test_the_learned_agents_are_marked_learned_and_observation_only():
    import agents
    from agents.zoo import ZooAgent

    assert ZooAgent.learned is True and ZooAgent.privileged is False
    with pytest.raises(AttributeError, match="PPOAgent was removed: every learned agent is agents.ZooAgent"):
        agents.PPOAgent  # noqa: B018  (how to move, not a bare AttributeError)
    ppo = registry.make("ppo")  # the wrapper carries the wrapped agent's marks
    assert ppo.learned is True and ppo.privileged is False and ppo.batched is True


def test_the_learned_rows_are_the_v1_policies_and_the_earlier_ones_keep_working_by_a_v0_name():
    """``ppo`` is the rl-zoo3 camera-rate v1 policy with the scripted search, ``zoo-joint-rate`` and
    ``zoo-torque`` the joint-rate and torque v1 ones; the earlier policies run under names ending
    ``-v0``, outside the default and ``all`` sets: the zoo ones by their factories (import paths
    unchanged), ``ppo-v0`` (f3r_train's PPO) by ZooAgent from its zoo-layout copy, agents/policies/ppo_v0."""
    from agents.zoo import ZooAgent

    expected = {"ppo": ("agents.zoo:searching_zoo_camera_rate", "default", "Floating3RCameraRate-v1"),
                "zoo-joint-rate": ("agents.zoo:searching_zoo_joint_rate_v1", "learned", "Floating3RJointRate-v1"),
                "zoo-torque": ("agents.zoo:searching_zoo_torque_v1", "learned", "Floating3R-v1"),
                "zoo-torque-v0": ("agents.zoo:searching_zoo_torque", "extra", "Floating3R-v0"),
                "ppo-v0": ("agents.zoo:searching_ppo_v0", "extra", "Floating3RCameraRate-v0"),
                "zoo-joint-rate-v0": ("agents.zoo:searching_zoo_joint_rate", "extra", "Floating3RJointRate-v0")}
    for name, (factory, group, env_id) in expected.items():
        entry = registry.NAMED[name]
        assert (entry.factory, entry.group) == (factory, group), name
        if env_id is not None:
            assert env_id in entry.about, name
            inner = registry.make(name).agent
            assert isinstance(inner, ZooAgent) and inner.env_id == env_id, name
    from agents.zoo import DEFAULT_PPO_V0_POLICY

    earlier = registry.make("ppo-v0")
    assert earlier.agent.path == DEFAULT_PPO_V0_POLICY and earlier.name == "PPO"  # PPOAgent's label, kept
    assert earlier.fixed_sight and earlier.converts and earlier.batched


def test_the_registry_refuses_an_unknown_name_and_a_malformed_entry():
    with pytest.raises(ValueError, match=r"unknown agent 'nope': the named agents are pd, pointing"):
        registry.make("nope")
    with pytest.raises(ValueError, match="group must be one of default, learned, extra"):
        registry.Named("a:b", "other", "x")
    with pytest.raises(ValueError, match="tracks must be a non-empty subset"):
        registry.Named("a:b", "extra", "x", tracks=("moon",))
    with pytest.raises(ValueError, match="factory must be 'module:Factory'"):
        registry.Named("a.b", "extra", "x")


def test_agents_import_at_module_top_but_the_optional_dependencies():
    """A function-local import in agents/ only for an optional dependency (torch and the RL
    libraries, matplotlib): every other dependency is at the module's top, where it can be seen."""
    optional = {"torch", "stable_baselines3", "sb3_contrib", "rl_zoo3", "matplotlib"}
    local = []
    for path in sorted((Path(__file__).resolve().parent.parent / "agents").glob("*.py")):
        tree = ast.parse(path.read_text())
        for function in ast.walk(tree):
            if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(function):
                if isinstance(node, ast.Import):
                    modules = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom):
                    modules = [node.module or ""]
                else:
                    continue
                local += [f"{path.name}:{node.lineno} {m}" for m in modules if m.partition(".")[0] not in optional]
    assert local == []


def test_the_removed_ppo_module_says_where_its_parts_went():
    with pytest.raises(ImportError, match=r"PPOAgent was removed: .*agents\.zoo\.ppo_v0_agent\(\)"):
        from agents.ppo import PPOAgent  # noqa: F401
    result = subprocess.run([sys.executable, "-m", "agents.ppo", "--evaluate"], capture_output=True, text=True)
    assert result.returncode == 1 and "python benchmark.py --agents ppo-v0" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
