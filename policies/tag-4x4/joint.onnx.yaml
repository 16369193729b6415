# The joint network of configs/tag-4x4.yaml: the raw positions in, [N, agents, actions] out.
input: obs
output: joint
encoding: factors
scale: [1, 1, 1, 1]
offset: [0, 0, 0, 0]
action_from: argmax
