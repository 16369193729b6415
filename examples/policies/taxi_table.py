"""A process policy for Taxi-v3 that answers from a CSV table (the smallest
real program: the spec's factor values in, the table's action out).

    rrcf explain --spec configs/taxi-v3.yaml \
      --policy 'exec:python3 examples/policies/taxi_table.py policies/taxi-v3/optimal.csv' --state 0,1,2,1
"""
import csv
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from rrcf_policy import serve  # noqa: E402

table = {}
with open(sys.argv[1], newline="") as f:
    for row in csv.DictReader(f):
        action = row.pop("action")
        table[tuple(sorted(row.items()))] = action


def act(states, space):
    out = []
    for s in states:
        key = tuple(sorted((name, str(value)) for name, value in space.values(s).items()))
        out.append(table[key])
    return out


serve(act, name="taxi table " + os.path.basename(sys.argv[1]))
