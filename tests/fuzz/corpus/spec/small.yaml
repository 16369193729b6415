name: f
factors:
  - {name: x, kind: numeric, range: [-1, 2], weight: 2, frozen: true}
actions: [A]
distance: hamming
