"""docs/cluster.md's recipe for a hyperparameter search over several processes or machines: the
study created once in one storage (``optuna create-study``), then N ``python -m rl_zoo3.train
--optimize --storage URL --study-name NAME`` workers drawing their trials from it. Here N = 2
processes at once on one SQLite file, a tiny budget (one trial of 1024 steps each).

Each worker's trials are told apart (each has its own ``--optimization-log-path``, where the zoo
writes a ``trial_<number>/`` folder for every trial it runs), so the test shows that both processes
contributed trials to the one study, none twice.

rl_zoo3 and optuna come with the ``zoo`` extra; without them this skips."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from _timing import HANG_GUARD

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow  # ~40-60 s: two zoo processes of one tiny trial each, at once
def test_two_zoo_workers_on_one_storage_each_contribute_their_own_trials_to_the_one_study(tmp_path):
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is not installed (the zoo extra)")
    optuna = pytest.importorskip("optuna")
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    optuna_command = [sys.executable, "-c", "import sys; from optuna.cli import main; sys.exit(main())"]  # `optuna`
    created = subprocess.run([*optuna_command, "create-study", "--storage", storage, "--study-name", "f3r-ppo",
                              "--direction", "maximize"], capture_output=True, text=True, timeout=HANG_GUARD)
    assert created.returncode == 0, created.stderr[-2000:]
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "Floating3R-v0",
               "--gym-packages", "f3r_env", "--conf-file", str(ROOT / "hyperparams" / "ppo.yml"), "--optimize",
               "--storage", storage, "--study-name", "f3r-ppo", "--n-trials", "1", "--n-jobs", "1", "-n", "1024",
               "--n-evaluations", "1", "--eval-episodes", "1", "--sampler", "random", "--pruner", "none",
               "--num-threads", "1", "--verbose", "0"]
    workers = [tmp_path / f"worker{k}" for k in (1, 2)]
    processes = [subprocess.Popen([*command, "--seed", str(k), "-f", str(folder / "logs"),
                                   "--optimization-log-path", str(folder / "trials")],
                                  cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                 for k, folder in enumerate(workers, start=1)]
    outputs = [process.communicate(timeout=HANG_GUARD)[0] for process in processes]
    assert [process.returncode for process in processes] == [0, 0], outputs[0][-2000:] + outputs[1][-2000:]

    study = optuna.load_study(study_name="f3r-ppo", storage=storage)
    complete = sorted(trial.number for trial in study.trials if trial.state == optuna.trial.TrialState.COMPLETE)
    assert complete == [0, 1] and len(study.trials) == 2
    ran = [sorted(int(path.name.removeprefix("trial_")) for path in (folder / "trials").glob("trial_*"))
           for folder in workers]
    assert all(len(numbers) == 1 for numbers in ran), ran  # each worker ran its one trial...
    assert sorted(ran[0] + ran[1]) == complete, ran  # ...a different one, and they are the study's
    for folder in workers:  # each worker wrote its end-of-search report where its -f said
        assert len(list((folder / "logs" / "ppo").glob("report_*.csv"))) == 1
