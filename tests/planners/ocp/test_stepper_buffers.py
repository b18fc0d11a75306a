"""The compiled RK4 stepper writes through CasADi's buffer interface into numpy arrays it binds
once: every one of them must live as long as the stepper, or a step writes into freed memory
(the Lagrange output, never read, once was: heap corruption and random crashes of later
solves)."""

from __future__ import annotations

import gc

import numpy as np

from planners.ocp.cases import seeded_case
from planners.ocp.structured import stage_stepper


def test_a_step_writes_only_into_memory_the_stepper_keeps() -> None:
    model = seeded_case(3, 1).instance.model
    step = stage_stepper(model)
    gc.collect()
    # Small blocks freed by the stepper would be handed to these arrays' data first.
    victims = [np.full(2, 7.0) for _ in range(256)] + [np.full(8, 7.0) for _ in range(64)]
    step(np.zeros(model.n_x), 0.1, 0.0, np.zeros(model.n_theta), 2.0)
    assert all(np.all(v == 7.0) for v in victims)
