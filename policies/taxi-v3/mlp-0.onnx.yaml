# How a Taxi-v3 state feeds this network (see README: ONNX policies).
input: obs
output: logits
encoding: one_hot_index
