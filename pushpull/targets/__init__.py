"""What the runtime drives: the simulator, or robots through a hardware adapter (`interface`).

`simulator` is the batched 2-D world; `robotarium` drives the Georgia Tech Robotarium (its
simulator `rps` in process, or an exported submission); `simulate` runs a scenario on the
simulator from a file, as `pushpull mission run` does.
"""
