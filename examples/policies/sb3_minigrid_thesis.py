"""The thesis' MiniGrid model run by Stable-Baselines3 itself, as a process policy:
for each state rrcf asks, the agent is placed in the real environment
(MiniGrid-Empty-Random-6x6-v0 under MiniGrid's FullyObsWrapper), the thesis'
wrapper turns the grid into its 117 numbers, and `model.predict` answers. No
conversion and no declared encoding: the route for models the converter refuses
(CNN policies, Dict observations), and a check of the converted network's
answers (the tests compare the two routes over every state).

    .venv/bin/python3 -m pip ...   # scripts/install-deps.sh --with-tests makes .venv
    rrcf explain --spec configs/minigrid-thesis.yaml --state 1,2,down \\
      --policy 'exec:.venv/bin/python3 examples/policies/sb3_minigrid_thesis.py MODEL.zip'

The spec's x is MiniGrid's row and its y the column (docs/thesis.md): the agent
goes to agent_pos (y, x). Needs gymnasium, minigrid and stable-baselines3.
"""
import os
import sys

import gymnasium as gym
import minigrid  # noqa: F401 - registers the MiniGrid environments
import numpy as np
from minigrid.wrappers import FullyObsWrapper
from stable_baselines3 import PPO

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from rrcf_policy import serve  # noqa: E402
from thesis_minigrid_imitation import DIRECTIONS, to_array, wrapper_state  # noqa: E402  (the wrapper, rebuilt)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: sb3_minigrid_thesis.py MODEL.zip")
    model = PPO.load(sys.argv[1], device="cpu")
    env = FullyObsWrapper(gym.make("MiniGrid-Empty-Random-6x6-v0"))
    env.reset(seed=0)
    inner = env.unwrapped

    def act(states, space):
        vectors = []
        for s in states:
            v = space.values(s)
            inner.agent_pos, inner.agent_dir = (v["y"], v["x"]), DIRECTIONS.index(v["dir"])
            obs = env.observation(inner.gen_obs())
            vectors.append(to_array(wrapper_state(obs["image"], obs["direction"], obs["mission"])))
        actions, _ = model.predict(np.array(vectors, dtype=np.float32), deterministic=True)
        return [int(a) for a in actions]

    serve(act)


if __name__ == "__main__":
    main()
