# The plant alone, free-running in lockstep with no inputs: a smoke test of the graph.
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 10.0
    required_inputs: []
