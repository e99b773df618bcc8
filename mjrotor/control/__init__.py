"""Closed-loop flight: a cascaded controller and a saturating allocator for any airframe."""
