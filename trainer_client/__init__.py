"""The trainer side of safestep: teacher clients, Safety-Gymnasium tasks, the OmniSafe trainer."""
