# Test space for the ONNX encodings (tools/make_test_models.py).
name: onnx-fixture
factors:
  - {name: a, kind: numeric, range: [-1, 2]}
  - {name: c, kind: categorical, values: [r, g, b]}
  - {name: h, kind: cyclic, size: 4}
actions: [A0, A1, A2, A3]
observation:
  encoding: template
  base: [0.25, 0, 0.7, -0.3, 0, 0]
  slots: {a: 1, c: 4, h: 5}
  scale: {a: 0.5, h: 2.0}
  offset: {a: 1.0, h: -1.0}
