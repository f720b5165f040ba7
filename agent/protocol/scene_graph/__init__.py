"""The monitor stream's scene graph (docs/server-facts.md §8), both directions in one place.

* :mod:`~agent.protocol.scene_graph.static_scene`: the real 0.7.3 server's recorded static text
  (game parameters, play-mode list, the 35 static top-level nodes, the ball mesh and the NAO
  body-part children);
* :mod:`~agent.protocol.scene_graph.writer`: writes full (``RSG``) and partial (``RDS``) scene
  expressions and the game-state predicate lists (used by the stub's monitor port);
* :mod:`~agent.protocol.scene_graph.reader`: the model a monitor keeps from those frames, with
  the ball and the agents found by content (used by the trainer's monitor client);
* :mod:`~agent.protocol.scene_graph.delta_text`: the reader's fast path for partial frames of a
  known shape, on their text;
* :mod:`~agent.protocol.scene_graph.snapshot`: what the reader gives out (game state, agent poses,
  one frame's snapshot).

The modules are imported by name; this package re-exports nothing, so ``import agent.protocol``
stays light for the agent.
"""
