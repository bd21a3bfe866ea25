#!/usr/bin/env python3
"""PPO (Schulman et al., 2017) on hlmpc.DecisionEnv: a standard deep-RL baseline that chooses the
same decisions z as hlmpc's re-deciding learner, every decision period, through the same MPC, on
the same curriculum-3 scenarios and rewards (R_LC, split over the decisions). The actor is the
paper's MLP (10 -> 128 x 4 -> 13) on the re-deciding policy's inputs and output map, so the mean
policy is saved as an hlmpc policy file that `hlmpc-eval --method mpc-crl --policy FILE`
evaluates like any other.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/ppo_decisions.py --out ppo.json \
        [--minutes 10] [--envs 16] [--decision-period 1] [--seed 1] [--threads 0]

Clipped surrogate, GAE, a separate value network, rewards divided by R_max = 100 and clipped
below at -10 (a long contact otherwise outweighs a hundred merges). The budget is wall time.
"""
import argparse
import math
import sys
import time

import numpy as np
import torch

import hlmpc
from train_torch import flat_parameters, torch_mlp


def network_input(obs, mean, scale):
    """The re-deciding policy's network input (the ego frame of docs/learning.md): the gap's and
    the front vehicle's p_x from the ego's, the episode time in the slot of the ego's p_x."""
    x = obs[:10].copy()
    x[4] -= x[0]
    x[7] -= x[0]
    x[0] = obs[10]
    return (x - mean) / scale


def decision(policy, y, obs):
    """z for network output y: the output map, and the countdown of its tracking time (z holds
    the time-to-go from the decision, the network an episode time)."""
    z = policy.output_to_decision(y, obs[:10])
    z[12] -= obs[10]
    return z


def collect(envs, actor, log_std, critic, policy, mean, scale, seeds, threads):
    """One episode in each environment; returns per-episode lists of transitions and outcomes."""
    obs = [env.reset(seed=int(s))[0] for env, s in zip(envs, seeds)]
    active = list(range(len(envs)))
    steps = [[] for _ in envs]
    outcomes = [None] * len(envs)
    while active:
        x = torch.from_numpy(np.array([network_input(obs[i], mean, scale) for i in active]))
        with torch.no_grad():
            mu = actor(x)
            y = mu + torch.exp(log_std) * torch.randn_like(mu)
            logp = torch.distributions.Normal(mu, torch.exp(log_std)).log_prob(y).sum(-1)
            value = critic(x).squeeze(-1)
        zs = np.array([decision(policy, y[k].numpy(), obs[i]) for k, i in enumerate(active)])
        results = hlmpc.step_batch([envs[i] for i in active], zs, threads)
        still = []
        for k, (i, (o, reward, terminated, truncated, info)) in enumerate(zip(active, results)):
            steps[i].append((x[k], y[k], logp[k], max(reward / 100.0, -10.0), value[k]))
            obs[i] = o
            if terminated or truncated:
                outcomes[i] = info["outcome"]
            else:
                still.append(i)
        active = still
    return steps, outcomes


def advantages(steps, gamma, lam):
    """GAE over each finished episode (the value after the end is 0)."""
    rows = []
    for episode in steps:
        gae, next_value = 0.0, 0.0
        out = []
        for x, y, logp, reward, value in reversed(episode):
            delta = reward + gamma * next_value - float(value)
            gae = delta + gamma * lam * gae
            out.append((x, y, logp, gae, gae + float(value)))
            next_value = float(value)
        rows.extend(reversed(out))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="policy file to write (the mean policy)")
    parser.add_argument("--minutes", type=float, default=10.0, help="wall-time budget")
    parser.add_argument("--envs", type=int, default=16, help="episodes per iteration")
    parser.add_argument("--decision-period", type=float, default=1.0, help="seconds")
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument("--epochs", type=int, default=4, help="PPO epochs per iteration")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=int, default=0, help="C++ threads (0: all cores)")
    args = parser.parse_args()
    if args.minutes <= 0 or args.envs < 1 or args.decision_period <= 0 or args.epochs < 1:
        sys.exit("ppo_decisions.py: --minutes, --envs, --decision-period and --epochs must be "
                 "positive")

    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)
    policy = hlmpc.new_policy(seed=args.seed, decision_period=args.decision_period)
    mean, scale = policy.normalisation_mean, policy.normalisation_scale
    actor = torch_mlp(policy)
    log_std = torch.nn.Parameter(torch.full((13,), math.log(0.5), dtype=torch.float64))
    critic = torch.nn.Sequential(torch.nn.Linear(10, 64), torch.nn.Tanh(), torch.nn.Linear(64, 64),
                                 torch.nn.Tanh(), torch.nn.Linear(64, 1)).double()
    optimiser = torch.optim.Adam([*actor.parameters(), log_std, *critic.parameters()],
                                 lr=args.learning_rate)
    envs = [hlmpc.DecisionEnv(curriculum=3, decision_period=args.decision_period)
            for _ in range(args.envs)]
    budget = 60.0 * args.minutes
    start = time.perf_counter()
    episodes, iteration, recent = 0, 0, []
    while time.perf_counter() - start < budget:
        seeds = rng.integers(0, 2**63, size=args.envs)
        steps, outcomes = collect(envs, actor, log_std, critic, policy, mean, scale, seeds,
                                  args.threads)
        episodes += len(outcomes)
        recent = (recent + [o == "success" for o in outcomes])[-200:]
        rows = advantages(steps, gamma=0.99, lam=0.95)
        x = torch.stack([r[0] for r in rows])
        y = torch.stack([r[1] for r in rows])
        old_logp = torch.stack([r[2] for r in rows])
        adv = torch.tensor([r[3] for r in rows], dtype=torch.float64)
        ret = torch.tensor([r[4] for r in rows], dtype=torch.float64)
        adv = (adv - adv.mean()) / (adv.std() + 1e-8) if len(rows) > 1 else adv
        for _ in range(args.epochs):
            for batch in torch.randperm(len(rows)).split(64):
                dist = torch.distributions.Normal(actor(x[batch]), torch.exp(log_std))
                ratio = torch.exp(dist.log_prob(y[batch]).sum(-1) - old_logp[batch])
                surrogate = torch.min(ratio * adv[batch],
                                      torch.clamp(ratio, 0.8, 1.2) * adv[batch])
                value_loss = (critic(x[batch]).squeeze(-1) - ret[batch]).pow(2).mean()
                loss = -surrogate.mean() + 0.5 * value_loss
                optimiser.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_([*actor.parameters(), log_std], 10.0)
                optimiser.step()
        iteration += 1
        elapsed = time.perf_counter() - start
        print(f"iteration {iteration}: {episodes} episodes, {len(rows)} decisions, success of "
              f"the last {len(recent)} episodes {np.mean(recent):.2f}, {episodes / elapsed:.1f} "
              f"episodes/s, {max(budget - elapsed, 0):.0f} s left", file=sys.stderr, flush=True)
    policy.parameters = flat_parameters(actor)
    hlmpc.save_policy(args.out, policy)
    print(f"PPO: {iteration} iterations, {episodes} episodes in {time.perf_counter() - start:.0f} "
          f"s; wrote {args.out} (evaluate: hlmpc-eval --method mpc-crl --policy {args.out})")


if __name__ == "__main__":
    main()
