#!/usr/bin/awk -f
# A process policy in plain awk (JSON-lines framing): a Taxi-v3 heuristic that
# drives straight at the passenger, then at the destination, ignoring walls.
# Run it through taxi_heuristic.sh (mawk needs -W interactive to read lines):
#   rrcf explain --spec configs/taxi-v3.yaml --policy 'exec:sh examples/policies/taxi_heuristic.sh' --state 0,1,2,1
# Each request line is {"id":N,"states":[[x,y,P,D],...]} (factor positions);
# the answer is one line {"id":N,"actions":[a,...]} of action indices
# (0 SOUTH, 1 NORTH, 2 EAST, 3 WEST, 4 PICKUP, 5 DROPOFF).
BEGIN {
    # R, G, Y, B as (row, column)
    row[0] = 0; col[0] = 0; row[1] = 0; col[1] = 4; row[2] = 4; col[2] = 0; row[3] = 4; col[3] = 3
}
NR == 1 {  # the handshake: answer it, ask for JSON lines
    print "{\"protocol\": \"rrcf.policy/1\", \"framing\": \"json\", \"name\": \"taxi heuristic (awk)\"}"
    fflush()
    next
}
{
    line = $0
    id = line
    sub(/^\{"id":/, "", id)
    sub(/,.*$/, "", id)
    sub(/^.*"states":\[\[/, "", line)
    sub(/\]\]\}$/, "", line)
    n = split(line, states, /\],\[/)
    out = "{\"id\":" id ",\"actions\":["
    for (i = 1; i <= n; i++) {
        split(states[i], f, ",")
        x = f[1]; y = f[2]; p = f[3]; d = f[4]
        target = (p < 4) ? p : d
        if (x == row[target] && y == col[target]) a = (p < 4) ? 4 : 5
        else if (y < col[target]) a = 2
        else if (y > col[target]) a = 3
        else if (x < row[target]) a = 0
        else a = 1
        out = out (i > 1 ? "," : "") a
    }
    print out "]}"
    fflush()
}
