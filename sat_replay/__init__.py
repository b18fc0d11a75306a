"""sat_replay: plan, record and replay UAV search-and-track missions."""

__version__ = "0.1.0"
