# Gymnasium Taxi-v3 without the 100 states where the passenger waits at its
# destination (P = D, never a decision state): 400 valid states. The index is
# Gymnasium's ((x*5 + y)*5 + P)*4 + D.
name: taxi-v3-valid
description: Taxi-v3 with taxi row x, column y, passenger location P and destination D
factors:
  - {name: x, kind: numeric, range: [0, 4]}       # taxi row
  - {name: y, kind: numeric, range: [0, 4]}       # taxi column
  - {name: P, kind: categorical, values: [R, G, Y, B, InTaxi]}
  - {name: D, kind: categorical, values: [R, G, Y, B]}
actions: [SOUTH, NORTH, EAST, WEST, PICKUP, DROPOFF]
distance: hybrid
# A passenger waiting at its destination is no state of the game (the episode
# has ended): rrcf never asks about such states, counts or reports them.
constraints:
  - P != D || P == InTaxi
# Pictures (rrcf render, explain --render): one panel per passenger location
# (rows) and destination (columns), the 5x5 map with its walls and R/G/Y/B.
render:
  grid: {x: y, y: x, origin: top-left}      # cell column: taxi column y; cell row: taxi row x
  facets: {rows: P, cols: D}
  overlay:
    walls: [[2, 0, 2, 2], [1, 3, 1, 5], [3, 3, 3, 5]]
    landmarks: [{at: [0, 0], label: R}, {at: [4, 0], label: G}, {at: [0, 4], label: Y}, {at: [3, 4], label: B}]
