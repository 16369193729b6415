# A toy Markov game of two agents on a 4x4 grid: a predator and its prey, each
# choosing one of five moves. The policy gives both agents' actions; --agent
# says whose decision to explain (tools/make_tag_game.py writes the policies).
name: tag-4x4
description: predator and prey on a 4x4 grid (y grows downwards)
factors:
  - {name: px, kind: numeric, range: [0, 3]}
  - {name: py, kind: numeric, range: [0, 3]}
  - {name: qx, kind: numeric, range: [0, 3]}
  - {name: qy, kind: numeric, range: [0, 3]}
actions: [stay, north, south, east, west]
agents: [predator, prey]
distance: hybrid
