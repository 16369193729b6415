# Gymnasium Taxi-v3: the full 500-state universe (the 100 states with P = D
# included, as in the thesis' reference implementation). The state index is
# Gymnasium's ((x*5 + y)*5 + P)*4 + D.
name: taxi-v3
description: Taxi-v3 with taxi row x, column y, passenger location P and destination D
factors:
  - {name: x, kind: numeric, range: [0, 4]}       # taxi row
  - {name: y, kind: numeric, range: [0, 4]}       # taxi column
  - {name: P, kind: categorical, values: [R, G, Y, B, InTaxi]}
  - {name: D, kind: categorical, values: [R, G, Y, B]}
actions: [SOUTH, NORTH, EAST, WEST, PICKUP, DROPOFF]
distance: hybrid
