"""``pilot train-rl``: the NavRL-style policy trained by PPO (Stable-Baselines3) in NavRL's
training scenes (:mod:`pilot.sim.navrl_env`; torch and ``stable-baselines3``:
``pilot-uav[train]``).

The library is Stable-Baselines3's ``PPO`` with NavRL's Beta policy
(:mod:`pilot.baselines.navrl.ppo`); the settings are docs/baselines.md's 2-core
scale-down of NavRL's ``ppo.yaml``: 64 scenes × 128 steps an iteration
(:class:`~pilot.sim.navrl_vector.NavRLVectorEnv`, stepped together in this process; upstream
flies 1024 × 32), 4 epochs of 16 minibatches (512), Adam 5 × 10⁻⁴, clip 0.1, γ = 0.94
(NavRL's 0.99 at 62.5 Hz, the same 1.6 s horizon at 10 Hz), λ = 0.95, grad norm 5, entropy
10⁻³/3 and value 1/3 (NavRL's loss divided by its actor weight 3). What SB3 costs in
fidelity: an MSE value loss (NavRL: Huber δ = 10, the max of clipped and unclipped), rewards
normalised by a running return std (``VecNormalize``) instead of NavRL's ValueNorm of the
targets, one Adam over all weights instead of three, and one grad-norm clip over all weights
(NavRL clips actor and critic apart and not the trunk).

One process: the scenes step in numba on one thread between the policy's batched samples,
and torch (the samples and the update) runs on its default threads, the machine's cores.

Run directory ``out``:

- ``last.zip`` + ``vecnormalize.pkl``: SB3's own resume state (pickles; kept in the run, never
  shipped), written at every evaluation and at the end; ``--resume`` continues from them;
- ``best.safetensors``: the network with the best held-out success rate (ties: the higher
  return), ``model.safetensors`` the last one (both a
  :class:`~pilot.baselines.navrl.network.NavRLNetwork`);
- ``history.jsonl``: one line per evaluation: steps, wall time, its split (``collect_s``:
  stepping the scenes and the policy's samples; ``update_s``: PPO's epochs; ``eval_s``:
  the held-out flights), held-out SR and return;
- ``tb/``: TensorBoard (SB3's ``rollout/ep_rew_mean``, ``rollout/success_rate``,
  ``train/entropy_loss``, ``train/approx_kl``, … and ``eval/success_rate``, ``eval/return``);
- ``config.json``.

Held-out evaluation: ``eval_episodes`` trials of the training family at seeds from
:data:`HELD_OUT_SEED` (above any seed a training env draws), the Beta mean as the action,
under the harness's rules (success at 0.5 m, its time limit).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.sim.navrl_env import NavRLEnv
from pilot.sim.navrl_vector import NavRLVectorEnv
from pilot.validation import check_out_dir

#: training envs draw trial seeds below 2³¹ − 1; the held-out ones start here
HELD_OUT_SEED = 2**31


@dataclass(frozen=True)
class RLConfig:
    """``pilot train-rl``'s settings (see the module docstring); ``total_steps`` counts env
    steps (10 Hz decisions) over all envs."""

    out: str
    total_steps: int = bounded(
        2_000_000, ge=1, le=10**9, unit="steps", kind="computational",
        note="10⁷ take 1.2–1.4 h on the 2-core VM (bench_navrl_env): 10⁹ is about a week "
             "(upstream's run: 4.3 × 10⁸)")
    seed: int = bounded(0, ge=0, le=2**32 - 1, kind="computational",
                        note="SB3 seeds numpy's legacy np.random.seed, which takes < 2³²")
    envs: int = bounded(64, ge=1, le=4096, kind="computational",
                        note="scenes stepped together in this process (NavRLVectorEnv); "
                             "upstream flies 1024, and the rollout buffer holds envs × "
                             "n_steps observations")
    arena: str = "varied"
    n_steps: int = bounded(
        128, ge=1, le=100_000, unit="steps", kind="computational",
        note="the rollout buffer holds n_steps × envs observations of 152 floats: 10⁵ × 64 "
             "is 4 GB")
    batch_size: int = bounded(
        512, ge=2, le=100_000, kind="computational",
        note="SB3 normalises advantages per minibatch, which needs 2; a minibatch is one "
             "forward and backward pass over that many observations")
    epochs: int = bounded(4, ge=1, le=100, kind="computational",
                          note="passes over each rollout: 100 is 25 × the default 4")
    learning_rate: float = bounded(5e-4, gt=0, le=1, kind="computational",
                                   note="Adam's step size: beyond 1 it diverges (default 5 × 10⁻⁴)")
    clip_range: float = bounded(0.1, gt=0, lt=1, kind="definition",
                                note="PPO clips the probability ratio to [1 − ε, 1 + ε]")
    gamma: float = bounded(0.94, ge=0, le=1, kind="definition")
    gae_lambda: float = bounded(0.95, ge=0, le=1, kind="definition")
    ent_coef: float = bounded(1e-3 / 3, ge=0, le=1, kind="computational",
                              note="a loss weight, not a sign flip: beyond 1 the entropy bonus "
                                   "outweighs the policy loss (default 10⁻³/3)")
    vf_coef: float = bounded(1 / 3, ge=0, le=10, kind="computational",
                             note="a loss weight, not a sign flip: beyond 10 the value loss "
                                  "swamps the policy loss (default 1/3)")
    max_grad_norm: float = bounded(5.0, gt=0, le=1e3, kind="computational",
                                   note="the gradient-norm clip (default 5): 10³, 200 × it, "
                                        "is no clip in effect")
    eval_every_steps: int = bounded(100_000, ge=1, le=10**9, unit="steps", kind="computational",
                                    note="steps between evaluations: at most total_steps' "
                                         "bound")
    eval_episodes: int = bounded(
        20, ge=1, le=10_000, kind="computational",
        note="each evaluation flies its episodes in one process: 10⁴ is hours")

    def __post_init__(self) -> None:
        check_domains(self)
        for name in ("total_steps", "envs", "n_steps", "batch_size", "epochs",
                     "eval_every_steps", "eval_episodes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"train-rl: {name} must be an integer, got {value!r}")


def evaluate_policy(network, arena: str, episodes: int, seed: int = HELD_OUT_SEED
                    ) -> dict[str, float]:
    """Held-out success rate and mean return of a :class:`NavRLNetwork` (its Beta mean)."""
    import torch

    env = NavRLEnv(arena, training=False)
    successes, returns = 0, []
    for i in range(episodes):
        observation, _ = env.reset(seed=seed + i)
        total, done = 0.0, False
        while not done:
            with torch.no_grad():
                action = network(torch.as_tensor(observation)[None]).numpy()[0]
            observation, reward, terminated, truncated, info = env.step(action)
            total += reward
            done = terminated or truncated
        successes += bool(info["is_success"])
        returns.append(total)
    return {"success_rate": successes / episodes, "return": float(np.mean(returns))}


#: the phases of ``history.jsonl``'s wall-time split (s, summed over the run)
PHASES = ("collect_s", "update_s", "eval_s")
#: what a run's directory holds
RUN_FILES = ("config.json", "last.zip", "vecnormalize.pkl", "tb", "history.jsonl",
             "best.safetensors", "model.safetensors")


def train_rl(config: RLConfig, resume: bool = False, progress: bool = True) -> dict:
    """Train (or, with ``resume``, continue) a NavRL-style policy; returns the last
    evaluation's record. See the module docstring for the run directory."""
    from safetensors.torch import save_file
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from tqdm import tqdm

    from pilot.baselines.navrl.ppo import NavRLPolicy, network_from_policy
    from pilot.rollout.sb3_env import SB3VectorEnv

    out = check_out_dir(config.out, RUN_FILES, "a training run", overwrite=False, same=True)
    last = out / "last.zip"
    if last.exists() and not resume:
        raise ConfigError(f"{out} holds a training run; pass --resume to continue it or "
                          f"choose another --out")
    if resume and not last.exists():
        raise ConfigError(f"--resume: {out} holds no run to continue (no last.zip)")
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(asdict(config), indent=1) + "\n")

    vec = VecMonitor(SB3VectorEnv(NavRLVectorEnv(config.envs, config.arena)))
    if resume:
        vec = VecNormalize.load(str(out / "vecnormalize.pkl"), vec)
        model = PPO.load(str(last), env=vec, device="cpu")
    else:
        vec = VecNormalize(vec, norm_obs=False, norm_reward=True, gamma=config.gamma)
        vec.seed(config.seed)
        model = PPO(NavRLPolicy, vec, learning_rate=config.learning_rate,
                    n_steps=config.n_steps, batch_size=config.batch_size,
                    n_epochs=config.epochs, gamma=config.gamma, gae_lambda=config.gae_lambda,
                    clip_range=config.clip_range, ent_coef=config.ent_coef,
                    vf_coef=config.vf_coef, max_grad_norm=config.max_grad_norm,
                    tensorboard_log=str(out / "tb"), seed=config.seed, device="cpu", verbose=0)
    history_path = out / "history.jsonl"
    history = [json.loads(line) for line in history_path.read_text().splitlines()] \
        if resume and history_path.exists() else []
    best = max(((h["success_rate"], h["return"]) for h in history), default=(-1.0, -np.inf))
    wall0 = history[-1]["wall_s"] if history else 0.0
    started = time.perf_counter()

    class Evaluate(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = (model.num_timesteps // config.eval_every_steps + 1) \
                * config.eval_every_steps
            self.bar = tqdm(total=config.total_steps, initial=model.num_timesteps,
                            unit="step", desc="train-rl", disable=not progress)
            #: wall time (s) by phase, summed over the run (its resumes included)
            self.clock = {k: history[-1].get(k, 0.0) if history else 0.0 for k in PHASES}
            self.phase, self.mark = None, time.perf_counter()

        def _charge(self, phase: str | None) -> None:
            """Charge the time since the last mark to the running phase; ``phase`` runs next."""
            now = time.perf_counter()
            if self.phase is not None:
                self.clock[self.phase] += now - self.mark
            self.phase, self.mark = phase, now

        def _on_rollout_start(self) -> None:
            self._charge("collect_s")

        def _on_rollout_end(self) -> None:
            self._charge("update_s")

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            if self.num_timesteps >= self.next_eval:
                self.next_eval += config.eval_every_steps
                self.evaluate()
            return True

        def evaluate(self) -> dict:
            nonlocal best
            running = self.phase
            self._charge("eval_s")
            network = network_from_policy(model.policy)
            scores = evaluate_policy(network, config.arena, config.eval_episodes)
            self._charge(running)
            record = {"steps": int(self.num_timesteps),
                      "wall_s": round(wall0 + time.perf_counter() - started, 1),
                      **{k: round(v, 1) for k, v in self.clock.items()}, **scores}
            self.logger.record("eval/success_rate", record["success_rate"])
            self.logger.record("eval/return", record["return"])
            score = (record["success_rate"], record["return"])
            if score > best:
                best = score
                save_file(network.state_dict(), str(out / "best.safetensors"))
            history.append(record)
            with history_path.open("a") as f:
                f.write(json.dumps(record) + "\n")
            model.save(str(last))
            vec.save(str(out / "vecnormalize.pkl"))
            self.bar.set_postfix(sr=f"{record['success_rate']:.2f}",
                                 ret=f"{record['return']:.0f}")
            return record

    callback = Evaluate()
    try:
        remaining = config.total_steps - model.num_timesteps
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=callback,
                        reset_num_timesteps=not resume, tb_log_name="ppo")
        record = callback.evaluate() if not history or \
            history[-1]["steps"] != model.num_timesteps else history[-1]
    finally:
        callback.bar.close()
        vec.close()
    save_file(network_from_policy(model.policy).state_dict(), str(out / "model.safetensors"))
    return record
