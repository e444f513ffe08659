"""Reaching across machines, textual-free: the Foxglove live server and the lab room over Zenoh."""
