"""The cheapest process policy: answers action 0 for every state without
decoding the request, so a benchmark measures the protocol, not the policy."""
import sys

stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
hello = stdin.readline()
factors = hello.count(b'"stride"')
stdout.write(b'{"protocol": "rrcf.policy/1", "framing": "binary"}\n')
stdout.flush()
while True:
    head = stdin.read(8)
    if len(head) < 8:
        break
    n = int.from_bytes(head[4:], "little")
    left = 4 * n * factors
    while left:
        left -= len(stdin.read(left))
    stdout.write(head[:4] + bytes(4 * n))
    stdout.flush()
