name: wall
factors:
  - {name: x, kind: numeric, range: [0, 6]}
  - {name: y, kind: numeric, range: [0, 3]}
  - {name: h, kind: cyclic, values: [right, down, lefbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbt, up]}
actions: [GO, STOP]
constraints:
  - x + y <= 8 && !(h == up && y == 0)
forbid:
  - {x: 3, y: 0}
  - {x: 3, h: left}
