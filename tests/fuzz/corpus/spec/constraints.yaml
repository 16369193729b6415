# MiniGrid-Fetch-5x5-N2-v0: a 5x5 room whose outer ring is wall (interior x, y
# in 1..3, y downwards), two objects, each a key or a ball of one of MiniGrid's
# six colours, and a mission naming the type and colour to pick up.
# 5,038,848 combinations of factor values; the constraints keep those that can
# occur: no two objects, nor the agent and an object, share a cell, and the
# mission names one of the two objects.
name: minigrid-fetch-5x5-n2
description: MiniGrid Fetch 5x5 with two objects — agent pose, objects, mission
factors:
  - {name: x, kind: numeric, range: [1, 3]}
  - {name: y, kind: numeric, range: [1, 3]}
  - {name: dir, kind: cyclic, values: [right, down, left, up]}
  - {name: o1_type, kind: categorical, values: [key, ball]}
  - {name: o1_colour, kind: categorical, values: [red, green, blue, purple, yellow, grey]}
  - {name: o1_x, kind: numeric, range: [1, 3]}
  - {name: o1_y, kind: numeric, range: [1, 3]}
  - {name: o2_type, kind: categorical, values: [key, ball]}
  - {name: o2_colour, kind: categorical, values: [red, green, blue, purple, yellow, grey]}
  - {name: o2_x, kind: numeric, range: [1, 3]}
  - {name: o2_y, kind: numeric, range: [1, 3]}
  - {name: target_type, kind: categorical, values: [key, ball]}
  - {name: target_colour, kind: categorical, values: [red, green, blue, purple, yellow, grey]}
actions: [left, right, forward, pickup, drop, toggle, done]
distance: hybrid
constraints:
  - (x != o1_x || y != o1_y) && (x != o2_x || y != o2_y)
  - o1_x != o2_x || o1_y != o2_y
  - (o1_type == target_type && o1_colour == target_colour) || (o2_type == target_type && o2_colour == target_colour)
# One panel per heading; the other factors are held at the seed's values.
render:
  grid: {x: x, y: y, origin: top-left}
  facets: {cols: dir}
  overlay:
    outline: true
