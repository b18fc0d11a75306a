"""The replay engine: judge a planner on recorded missions, open-loop (the recorded flight,
counterfactual plans) or closed-loop (re-simulate the recorded world with another planner)."""
