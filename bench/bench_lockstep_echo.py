"""Child process of bench_lockstep.py: the bare ping-pong driver."""

from bench_lockstep import echo_main

if __name__ == "__main__":
    echo_main()
