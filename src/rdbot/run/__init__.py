"""Running the parts together: the lock-step simulation, the real-time shells, the supervisor."""
