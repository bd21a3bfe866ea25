#!/usr/bin/env python3
"""Trains the high-level policy from Python: the paper's MLP in PyTorch, the finite-difference
policy gradient from hlmpc's closed-loop rollouts (LaneChangeEnv.rollouts, C++ threads), Adam,
and the three curricula (C1: R_DV, C2 and C3: R_LC). Saves a policy file that
`hlmpc-eval --method mpc-crl --policy FILE` evaluates.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/train_torch.py --out policy.json \
        [--updates 20,60,120] [--scenarios 8] [--directions 3] [--sigma 0.5] [--seed 1]

The gradient is hlmpc's default learner's (docs/learning.md) without rank shaping: antithetic
random directions in the network's output space, over several scenarios per update. It is a
template for your own learning loop, not a copy of hlmpc-train's bytes.
"""
import argparse
import sys
import time

import numpy as np
import torch

import hlmpc


def torch_mlp(policy):
    """The policy's network as a torch.nn.Sequential with the same weights."""
    sizes = policy.sizes
    layers = []
    flat = policy.parameters
    offset = 0
    for i in range(len(sizes) - 1):
        fan_in, fan_out = sizes[i], sizes[i + 1]
        linear = torch.nn.Linear(fan_in, fan_out).double()
        # hlmpc: the weight matrix (out x in) column-major, then the bias.
        w = flat[offset:offset + fan_in * fan_out].reshape(fan_in, fan_out).T
        offset += fan_in * fan_out
        b = flat[offset:offset + fan_out]
        offset += fan_out
        with torch.no_grad():
            linear.weight.copy_(torch.from_numpy(np.ascontiguousarray(w)))
            linear.bias.copy_(torch.from_numpy(b))
        layers.append(linear)
        if i < len(sizes) - 2:
            layers.append(torch.nn.LeakyReLU(0.01))
    return torch.nn.Sequential(*layers)


def flat_parameters(net):
    """The torch network's weights in hlmpc's flat order."""
    parts = []
    for layer in net:
        if isinstance(layer, torch.nn.Linear):
            parts.append(layer.weight.detach().numpy().T.reshape(-1))
            parts.append(layer.bias.detach().numpy())
    return np.concatenate(parts)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="policy file to write")
    parser.add_argument("--updates", default="20,60,120", help="updates of C1,C2,C3")
    parser.add_argument("--scenarios", type=int, default=8, help="scenarios per update")
    parser.add_argument("--directions", type=int, default=3, help="antithetic pairs per scenario")
    parser.add_argument("--sigma", type=float, default=0.5, help="perturbation size (output space)")
    parser.add_argument("--learning-rate", type=float, default=1e-3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=int, default=0, help="rollout threads (0: all cores)")
    args = parser.parse_args()
    try:
        updates = [int(u) for u in args.updates.split(",")]
        assert len(updates) == 3 and all(u >= 0 for u in updates)
    except (ValueError, AssertionError):
        sys.exit(f"train_torch.py: --updates {args.updates}: give three counts, like 20,60,120")

    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)
    policy = hlmpc.new_policy(seed=args.seed)
    mean, scale = policy.normalisation_mean, policy.normalisation_scale
    net = torch_mlp(policy)
    optimiser = torch.optim.Adam(net.parameters(), lr=args.learning_rate)
    envs = [hlmpc.LaneChangeEnv(curriculum=c) for c in (1, 2, 3)]
    total = sum(updates)
    start = time.perf_counter()
    done = 0
    for stage, count in enumerate(updates):
        env = envs[stage]
        for _ in range(count):
            seeds = [int(s) for s in rng.integers(0, 2**63, size=args.scenarios)]
            observations = np.array([env.reset(s) for s in seeds])
            x = torch.from_numpy((observations - mean) / scale)
            y = net(x)  # (scenarios, |z|)
            y_np = y.detach().numpy()
            eps = rng.standard_normal((args.scenarios, args.directions, y_np.shape[1]))
            zs, rollout_seeds = [], []
            for k in range(args.scenarios):
                for d in range(args.directions):
                    for sign in (1.0, -1.0):
                        zs.append(policy.output_to_decision(y_np[k] + sign * args.sigma * eps[k, d],
                                                            observations[k]))
                        rollout_seeds.append(seeds[k])
            results = env.rollouts(np.array(zs), rollout_seeds, threads=args.threads)
            rewards = np.array([r["reward"] for r in results]).reshape(
                args.scenarios, args.directions, 2)
            # d E[R] / d y ~ mean over pairs of (R+ - R-) / (2 sigma) * eps.
            grad_y = ((rewards[..., 0] - rewards[..., 1])[..., None] * eps).mean(axis=1)
            grad_y /= 2 * args.sigma * args.scenarios
            optimiser.zero_grad()
            (-(y * torch.from_numpy(grad_y)).sum()).backward()  # ascend the reward
            torch.nn.utils.clip_grad_norm_(net.parameters(), 10.0)
            optimiser.step()
            done += 1
            elapsed = time.perf_counter() - start
            eta = elapsed / done * (total - done)
            print(f"\rupdate {done}/{total} (C{stage + 1}), mean reward {rewards.mean():8.2f}, "
                  f"{done / elapsed:.2f} updates/s, ETA {eta:.0f} s", end="", file=sys.stderr,
                  flush=True)
    print(file=sys.stderr)
    policy.parameters = flat_parameters(net)
    hlmpc.save_policy(args.out, policy)
    wall = time.perf_counter() - start
    print(f"trained {total} updates in {wall:.1f} s; wrote {args.out} "
          f"(evaluate: hlmpc-eval --method mpc-crl --policy {args.out})")


if __name__ == "__main__":
    main()
