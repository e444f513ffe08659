"""Widgets of the rhino-lab app; each shows one piece of data."""
