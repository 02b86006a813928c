"""Static, modal and time-integration solvers; none of them knows about elements."""
