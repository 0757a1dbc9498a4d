"""Compiled math and random streams shared by worlds and brains.

* :mod:`.fastmath`: branch-free exp, log, sin/cos, atan2 and sigmoid with the same bits in a
  scalar call, an LLVM-vectorised loop and the pure-Python references.
* :mod:`.rng`: splitmix64 and the two streams built on it (xoshiro256** for the foraging
  world, splitmix64 as a counter stream for the transport world).

Nothing here knows a world, a brain or an algorithm.
"""
