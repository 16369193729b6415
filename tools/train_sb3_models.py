#!/usr/bin/env python3
"""Trains the small Stable-Baselines3 models the tests convert (tests/fixtures/sb3/),
on real Gymnasium environments, and records SB3's own `predict` for every state.

    .venv/bin/python3 tools/train_sb3_models.py tests/fixtures/sb3

One model per algorithm and per observation space the converter supports:

| file | algorithm | environment | observation SB3 sees | rrcf's encoding |
|---|---|---|---|---|
| dqn-frozenlake.zip | DQN | FrozenLake-v1 4x4, not slippery | Discrete(16) | one_hot_index |
| ppo-taxi-multidiscrete.zip | PPO | Taxi-v3 | MultiDiscrete([5, 5, 5, 4]): env.decode | one_hot_factors |
| a2c-taxi-box.zip | A2C | Taxi-v3 | Box(0, 4, (4,)): env.decode as floats | factors |

Beside each NAME.zip, NAME.predict.json: {"sb3": version, "env": id, "actions":
[SB3's deterministic predict for state 0, 1, ...]} over every state index (the
environment's own, which the specs' is). The models are small ([32] hidden units)
and briefly trained (STEPS): they are real SB3 files of real environments, not good
policies. Needs .venv/ (scripts/install-deps.sh --with-tests: gymnasium,
stable-baselines3, Debian's PyTorch). Deterministic for a given seed on one machine."""
import json
import os
import sys

import gymnasium as gym
import numpy as np

STEPS = {"dqn-frozenlake": 20000, "ppo-taxi-multidiscrete": 150000, "a2c-taxi-box": 150000}


class Decoded(gym.ObservationWrapper):
    """Taxi-v3's state as its four decoded numbers, MultiDiscrete or a float Box."""

    def __init__(self, env, box):
        super().__init__(env)
        self.box = box
        self.observation_space = (gym.spaces.Box(0.0, 4.0, (4,), np.float32) if box
                                  else gym.spaces.MultiDiscrete([5, 5, 5, 4]))

    def observation(self, s):
        return self.encode(s)

    def encode(self, s):
        values = list(self.env.unwrapped.decode(int(s)))
        return np.array(values, dtype=np.float32 if self.box else np.int64)


def models():
    from stable_baselines3 import A2C, DQN, PPO
    frozen = gym.make("FrozenLake-v1", is_slippery=False)
    yield ("dqn-frozenlake", "FrozenLake-v1 (is_slippery=False)", frozen, lambda s: s, 16,
           lambda env: DQN("MlpPolicy", env, policy_kwargs={"net_arch": [32]}, learning_starts=500, seed=1,
                           exploration_fraction=0.5, device="cpu"))
    multi = Decoded(gym.make("Taxi-v3"), box=False)
    yield ("ppo-taxi-multidiscrete", "Taxi-v3 (MultiDiscrete decode)", multi, multi.encode, 500,
           lambda env: PPO("MlpPolicy", env, policy_kwargs={"net_arch": [32]}, n_steps=512, ent_coef=0.02, seed=1,
                           device="cpu"))
    box = Decoded(gym.make("Taxi-v3"), box=True)
    yield ("a2c-taxi-box", "Taxi-v3 (Box decode)", box, box.encode, 500,
           lambda env: A2C("MlpPolicy", env, policy_kwargs={"net_arch": [32]}, ent_coef=0.02, seed=1, device="cpu"))


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: train_sb3_models.py OUT_DIR")
    import stable_baselines3
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    for name, env_id, env, observe, states, make in models():
        model = make(env)
        model.learn(total_timesteps=STEPS[name])
        model.save(os.path.join(out, name + ".zip"))
        actions = [int(model.predict(observe(s), deterministic=True)[0]) for s in range(states)]
        with open(os.path.join(out, name + ".predict.json"), "w") as f:
            json.dump({"sb3": stable_baselines3.__version__, "env": env_id, "actions": actions}, f)
            f.write("\n")
        print(f"{name}: {STEPS[name]} steps on {env_id}; {len(set(actions))} distinct actions over {states} states")


if __name__ == "__main__":
    main()
