"""Evolution strategies: a second learner family beside PPO, on the same networks, arenas,
channels, rate accounting and held-out evaluation (``empirics.es.train``)."""
