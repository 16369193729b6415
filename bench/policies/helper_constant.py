"""A process policy through python/rrcf_policy.py's serve(): every request
decoded into tuples, one action per state (for the helper's own cost)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from rrcf_policy import serve  # noqa: E402

serve(lambda states, space: [0] * len(states))
