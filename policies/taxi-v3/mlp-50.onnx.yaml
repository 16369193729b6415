# How a Taxi-v3 state feeds this network (see docs/policies.md).
input: obs
output: logits
encoding: one_hot_index
