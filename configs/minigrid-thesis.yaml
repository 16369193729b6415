# The thesis' MiniGrid experiment (section 8.2, Tables 8.4-8.6): MiniGrid-Empty-Random-6x6-v0
# as the thesis' PPO model sees it. The agent moves over the 4x4 interior; the goal is
# always at (4, 4). The factors are named as the thesis code names them: `x` is the
# fourth number of the agent's entry, `y` the fifth. Its wrapper reads MiniGrid's
# full-grid image, indexed [column][row], as [row][column], so the thesis' x is
# MiniGrid's row (agent_pos[1]) and its y MiniGrid's column (agent_pos[0]): the
# thesis' seed s36 "agent (1, 2), facing down" is MiniGrid's agent_pos (2, 1).
# docs/thesis.md gives the evidence; tests/e2e/test_gymnasium.py checks the vector
# below against MiniGrid's FullyObsWrapper and the thesis wrapper for every state.
name: minigrid-thesis
description: MiniGrid-Empty-Random-6x6-v0, the thesis' 117-number symbolic observation
factors:
  - {name: x, kind: numeric, range: [1, 4]}          # MiniGrid's agent_pos[1] (the row)
  - {name: y, kind: numeric, range: [1, 4]}          # MiniGrid's agent_pos[0] (the column)
  - {name: dir, kind: cyclic, values: [right, down, left, up]}   # MiniGrid's agent_dir
actions: [left, right, forward, pickup, drop, toggle, done]
distance: hybrid
# The agent on the goal has ended the episode: not a decision state.
forbid:
  - {x: 4, y: 4}
# The observation the environment produces through the thesis' wrappers
# (FactorizedSymbolicWrapper, then PaddedObservationWrapper with 10 objects and
# 32 walls): the direction; 10 objects of (type, colour, state, x, y), sorted by
# type, largest first, so the agent (type 10, red, its state the direction) comes
# before the goal (type 8, green); 32 wall cells (x, y) in the wrapper's order;
# the goal's type and colour. Fed raw, as SB3 feeds a Box.
observation:
  encoding: template
  slots: {dir: [0, 3], x: 4, y: 5}
  base: [
      0,                       # 0: the direction (slot)
      10, 0, 0, 0, 0,            # 1-5: the agent: type 10, red, state = direction (slot), x, y (slots)
      8, 1, 0, 4, 4,             # 6-10: the goal: type 8, green, state 0, at (4, 4)
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,  # 11-50: eight empty object slots
      0, 0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 0, 5, 1, 5,
      2, 5, 3, 5, 4, 5, 5, 5, 0, 1, 0, 2, 0, 3, 0, 4,
      5, 1, 5, 2, 5, 3, 5, 4, 0, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,  # 51-114: 20 outer walls (x, y), 12 empty
      8, 1]                  # 115-116: the goal's type and colour
# One panel per heading, drawn as MiniGrid draws the room: columns MiniGrid's x
# (the thesis' y), rows its y (the thesis' x), row 1 at the top.
render:
  grid: {x: y, y: x, origin: top-left}
  facets: {cols: dir}
  overlay:
    outline: true
    landmarks: [{at: [3, 3], label: goal}]
