"""Betaflight 4.6's SITL: its source and build (:mod:`.source`, :mod:`.build`, the lock-step patch),
its process (:mod:`.process`), packets (:mod:`.packets`), mixer (:mod:`.mixer`), configuration
(:mod:`.config`) and the link the bridge flies it through (:mod:`.link`)."""
