"""The safestep teacher daemon: REST and Zenoh in front of one application core."""
