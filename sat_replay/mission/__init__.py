"""The one mission loop: source -> observers -> planner -> actuation, with sinks."""
