# MiniGrid-Empty-6x6-v0: a 6x6 room whose outer ring is wall, so the agent moves
# over the 4x4 interior (x, y in 1..4; y grows downwards, as in MiniGrid). The
# heading is cyclic, in MiniGrid's agent_dir order. The goal is always at (4, 4)
# in this environment: its position is a pair of frozen factors, fixed by the
# seed, so perturbations never move it. 1024 combinations, 960 valid states.
name: minigrid-empty-6x6
description: MiniGrid Empty 6x6 — agent pose and (frozen) goal position
factors:
  - {name: x, kind: numeric, range: [1, 4]}
  - {name: y, kind: numeric, range: [1, 4]}
  - {name: dir, kind: cyclic, values: [right, down, left, up]}
  - {name: goal_x, kind: numeric, range: [1, 4], frozen: true}
  - {name: goal_y, kind: numeric, range: [1, 4], frozen: true}
actions: [left, right, forward, pickup, drop, toggle, done]
distance: hybrid
# The agent standing on the goal has ended the episode: not a decision state.
constraints:
  - x != goal_x || y != goal_y
# One panel per heading; the room's interior as the grid, the goal marked.
render:
  grid: {x: x, y: y, origin: top-left}
  facets: {cols: dir}
  overlay:
    outline: true
    landmarks: [{at: [3, 3], label: goal}]
