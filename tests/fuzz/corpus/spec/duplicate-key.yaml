name: x
name: y
factors: [{name: a, kind: numeric, range: [0, 1]}]
actions: [p]
