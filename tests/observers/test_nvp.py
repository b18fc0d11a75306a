"""Theorem 1 (the necessary visitation period) against the plain covariance recursion and a
Monte Carlo of the estimation error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.stats import chi2

from sat_replay.observers import KalmanBank, ncv_transition
from sat_replay.observers.nvp import (
    NvpModel,
    first_positive_roots,
    necessary_visitation_period,
    necessary_visitation_periods,
    nvp_cubic_coefficients,
    nvp_set,
    position_variance_threshold_m2,
)
from sat_replay.types import Detection, TrackEstimate

# Table 5.1
Q_TABLE = 1e-4 * np.array([[10, 1, 1, 1], [1, 10, 1, 1], [1, 1, 50, 1], [1, 1, 1, 50]], float)
R_TABLE = np.array([[5.0, 2.5], [2.5, 5.0]])
DT_TABLE = 0.1
FOV_TABLE = 200.0
P_TABLE = 0.85
MAX_STEPS = 20_000
MC_SAMPLES = 40_000
MC_BLOCK = 50


def recursion_first_exceeding_step(
    P: np.ndarray, Q: np.ndarray, dt_s: float, threshold_m2: float, max_steps: int = MAX_STEPS
) -> int | None:
    """First k with max(var_x, var_y) > threshold under P <- A P A^T + dt Q, None past
    ``max_steps``: the brute force Theorem 1 is checked against."""
    A = ncv_transition(dt_s)
    Qk = dt_s * Q
    for k in range(max_steps + 1):
        if max(P[0, 0], P[1, 1]) > threshold_m2:
            return k
        P = A @ P @ A.T + Qk
    return None


def observed_covariance(Q: np.ndarray, R: np.ndarray, dt_s: float, observed_s: float) -> np.ndarray:
    """P of a Kalman filter started at P_0 (5.4b) and updated every step for ``observed_s``."""
    bank = KalmanBank(Q, R, dt_s, (-3.0, 3.0))
    for k in range(round(observed_s / dt_s) + 1):
        bank.step(k * dt_s, [Detection(1, 0.0, 0.0)])
    return bank.covariances()[0]


def table_covariance() -> np.ndarray:
    return observed_covariance(Q_TABLE, R_TABLE, DT_TABLE, 20.0)


def assert_within_one_step(
    P: np.ndarray, Q: np.ndarray, dt_s: float, fov_m: float, probability: float
) -> None:
    threshold = fov_m**2 / chi2.ppf(probability, 2)
    t_nvp = necessary_visitation_period(P, Q, dt_s, fov_m, probability)
    exceeding = recursion_first_exceeding_step(P, Q, dt_s, threshold)
    if exceeding is None:
        assert t_nvp / dt_s >= MAX_STEPS - 1
        return
    # The real root lies in (k_exceed - 1, k_exceed]: the bound holds at every whole step
    # before it and fails at the first step the recursion flags.
    n_star = t_nvp / dt_s
    assert exceeding - 1 - 1e-9 <= n_star <= exceeding + 1e-9, (n_star, exceeding)
    last_whole = necessary_visitation_period(P, Q, dt_s, fov_m, probability, whole_steps=True)
    assert abs(last_whole / dt_s - (exceeding - 1)) < 1.0 + 1e-9


@st.composite
def spd_matrices(draw: st.DrawFn, scale: float) -> np.ndarray:
    entries = draw(st.lists(st.floats(-1.0, 1.0), min_size=16, max_size=16))
    L = np.array(entries).reshape(4, 4)
    diag = draw(st.floats(1e-3, 1.0))
    return scale * (L @ L.T + diag * np.eye(4))


@st.composite
def process_noises(draw: st.DrawFn) -> np.ndarray:
    entries = draw(st.lists(st.floats(-1.0, 1.0), min_size=16, max_size=16))
    L = np.array(entries).reshape(4, 4)
    scale = draw(st.floats(1e-4, 1e-1))
    return scale * (L @ L.T + 0.05 * np.eye(4))


def test_table_5_1_example_gives_documented_nvp() -> None:
    # Theorem 1 as checked in docs/thesis-notes.md: Table 5.1's Q, R, dt, FOV 200 m, p = 0.85,
    # a filter observing for 20 s.
    t_nvp = necessary_visitation_period(table_covariance(), Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE)
    assert t_nvp == pytest.approx(180.6, abs=0.05)
    threshold = FOV_TABLE**2 / chi2.ppf(P_TABLE, 2)
    exceeding = recursion_first_exceeding_step(table_covariance(), Q_TABLE, DT_TABLE, threshold)
    assert exceeding == 1806


def test_whole_steps_is_the_last_whole_step_meeting_the_bound() -> None:
    P = table_covariance()
    real = necessary_visitation_period(P, Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE)
    whole = necessary_visitation_period(P, Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE, whole_steps=True)
    assert whole == pytest.approx(math.floor(real / DT_TABLE) * DT_TABLE)
    assert whole == pytest.approx(180.5)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    P=spd_matrices(scale=1.0),
    Q=process_noises(),
    dt_s=st.floats(0.05, 1.0),
    fov_m=st.floats(10.0, 300.0),
    probability=st.floats(0.05, 0.99),
)
def test_agrees_with_recursion_on_random_spd(
    P: np.ndarray, Q: np.ndarray, dt_s: float, fov_m: float, probability: float
) -> None:
    assert_within_one_step(P, Q, dt_s, fov_m, probability)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    q_scale=st.floats(0.1, 10.0),
    observed_s=st.floats(0.0, 40.0),
    dt_s=st.sampled_from([0.05, 0.1, 0.2]),
    fov_m=st.floats(30.0, 300.0),
    probability=st.floats(0.05, 0.99),
)
def test_agrees_with_recursion_on_filter_covariances(
    q_scale: float, observed_s: float, dt_s: float, fov_m: float, probability: float
) -> None:
    Q = q_scale * Q_TABLE
    P = observed_covariance(Q, R_TABLE, dt_s, observed_s)
    assert_within_one_step(P, Q, dt_s, fov_m, probability)


def test_three_real_roots_first_crossing() -> None:
    # A negative position-velocity covariance (and process noise) makes var_x rise, dip and
    # rise again: the cubic has three positive roots, and the NVP is the first crossing (where
    # the bound first fails), as the recursion says.
    P = np.diag([25.0, 1.0, 0.01, 0.01])
    P[0, 2] = P[2, 0] = -0.45
    Q = np.diag([1.0, 1e-3, 1.0, 1e-3])
    Q[0, 2] = Q[2, 0] = -0.99
    dt_s, probability = 0.001, 0.5
    fov_m = math.sqrt(25.001 * chi2.ppf(probability, 2))  # threshold just above var_x(0) = 25
    roots = np.roots(nvp_cubic_coefficients(P, Q, dt_s, fov_m, probability)[0])
    assert np.all(np.abs(roots.imag) == 0.0) and np.all(roots.real > 1.0)
    t_nvp = necessary_visitation_period(P, Q, dt_s, fov_m, probability)
    assert t_nvp == pytest.approx(dt_s * roots.real.min(), rel=1e-9)
    assert_within_one_step(P, Q, dt_s, fov_m, probability)


def test_closed_form_matches_numpy_roots() -> None:
    rng = np.random.default_rng(3)
    a = rng.uniform(1e-8, 1e-2, 500)
    b, c = rng.uniform(-1.0, 1.0, (2, 500))
    d = -rng.uniform(1e-3, 1e4, 500)
    ours = first_positive_roots(np.column_stack([a, b, c, d]))
    for row, root in zip(np.column_stack([a, b, c, d]), ours, strict=True):
        r = np.roots(row)
        real = r.real[(np.abs(r.imag) < 1e-7 * np.abs(r).max()) & (r.real > 0)]
        assert root == pytest.approx(real.min(), rel=1e-8)


def test_monte_carlo_probability_inside_fov() -> None:
    # Sample the error from N(0, P_k), propagate it with the NCV model (5.1) and its noise for
    # the NVP, count the fraction inside the FOV: at least p, and close to p as var_x ~ var_y.
    P = table_covariance()
    probability = P_TABLE
    t_nvp = necessary_visitation_period(P, Q_TABLE, DT_TABLE, FOV_TABLE, probability)
    inside = monte_carlo_fraction_inside(P, Q_TABLE, DT_TABLE, FOV_TABLE, t_nvp, seed=11)
    sampling_error = math.sqrt(probability * (1 - probability) / MC_SAMPLES)
    assert inside >= probability - 3 * sampling_error
    assert abs(inside - probability) <= 4 * sampling_error + 0.005


def test_monte_carlo_anisotropic_is_conservative() -> None:
    # var_y grows slower than var_x: the bound uses max(var_x, var_y), so the fraction inside
    # is well above p.
    Q = Q_TABLE.copy()
    Q[3, 3] = 5e-4
    P = observed_covariance(Q, R_TABLE, DT_TABLE, 20.0)
    probability = 0.7
    t_nvp = necessary_visitation_period(P, Q, DT_TABLE, FOV_TABLE, probability)
    inside = monte_carlo_fraction_inside(P, Q, DT_TABLE, FOV_TABLE, t_nvp, seed=12)
    assert inside >= probability + 0.05


def monte_carlo_fraction_inside(
    P: np.ndarray, Q: np.ndarray, dt_s: float, fov_m: float, t_s: float, seed: int
) -> float:
    """Fraction of errors e_0 ~ N(0, P) inside the FOV after the last whole step within
    ``t_s`` of e_{k+1} = A e_k + w_k, w_k ~ N(0, dt Q) (5.1), (5.4b)."""
    rng = np.random.default_rng(seed)
    n_samples = MC_SAMPLES
    error = rng.multivariate_normal(np.zeros(4), P, size=n_samples)
    n_steps = math.floor(t_s / dt_s + 1e-9)
    # The steps are taken in blocks of B: over a block the model is exactly
    # e <- A^B e + eta, eta ~ N(0, sum_{i<B} A^i Q_k A^iT), summed here by the recursion.
    for block in [MC_BLOCK] * (n_steps // MC_BLOCK) + [n_steps % MC_BLOCK]:
        A_block, noise_block = block_transition(block, dt_s, Q)
        if block == 0:
            continue
        noise_T = np.linalg.cholesky(noise_block).T
        # einsum rather than @: OpenBLAS threads make tall-thin products slow on shared cores
        noise = np.einsum("ij,nj->ni", noise_T.T, rng.standard_normal((n_samples, 4)))
        error = np.einsum("ij,nj->ni", A_block, error) + noise
    return float(np.mean(np.hypot(error[:, 0], error[:, 1]) <= fov_m))


def block_transition(n_steps: int, dt_s: float, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    A = ncv_transition(dt_s)
    A_block, noise = np.eye(4), np.zeros((4, 4))
    for _ in range(n_steps):
        A_block, noise = A @ A_block, A @ noise @ A.T + dt_s * Q
    return A_block, noise


def test_already_beyond_fov_is_zero() -> None:
    P = np.diag([1e5, 1.0, 1.0, 1.0])
    assert necessary_visitation_period(P, Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE) == 0.0
    at_threshold = np.diag([position_variance_threshold_m2(FOV_TABLE, P_TABLE), 1.0, 1.0, 1.0])
    assert necessary_visitation_period(at_threshold, Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE) == 0.0


@pytest.mark.parametrize(
    "P",
    [
        pytest.param(np.zeros((4, 4)), id="zero"),
        pytest.param(np.outer([1.0, 1.0, 0.1, 0.1], [1.0, 1.0, 0.1, 0.1]), id="rank-one"),
        pytest.param(np.diag([1.0, 1.0, 0.0, 0.0]), id="no-velocity-uncertainty"),
    ],
)
def test_singular_covariances(P: np.ndarray) -> None:
    assert_within_one_step(P, Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE)


def test_degenerate_process_noise_falls_back() -> None:
    # No velocity noise: the "cubic" is a quadratic (alpha = 0).
    Q = np.diag([1e-3, 1e-3, 0.0, 0.0])
    P = np.diag([1.0, 1.0, 1e-2, 1e-2])
    assert_within_one_step(P, Q, DT_TABLE, 50.0, 0.9)
    # Nothing grows at all (no velocity uncertainty, no noise): the bound never fails.
    static = np.diag([1.0, 1.0, 0.0, 0.0])
    assert math.isinf(necessary_visitation_period(static, np.zeros((4, 4)), 0.1, 50.0, 0.9))


@pytest.mark.parametrize("probability", [0.0, 1.0, -0.2, 1.5, math.nan, math.inf])
def test_probability_outside_open_interval_is_rejected(probability: float) -> None:
    with pytest.raises(ValueError, match="probability"):
        necessary_visitation_period(np.eye(4), Q_TABLE, DT_TABLE, FOV_TABLE, probability)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"dt_s": 0.0}, "dt_s"),
        ({"fov_radius_m": -1.0}, "fov_radius_m"),
        ({"P": np.eye(3)}, "P"),
        ({"P": np.diag([-1.0, 1.0, 1.0, 1.0])}, "P"),
        ({"Q": np.ones((4, 4)) + np.triu(np.ones((4, 4)))}, "Q"),
    ],
)
def test_bad_parameters_are_named(kwargs: dict[str, object], name: str) -> None:
    args: dict[str, object] = {
        "P": np.eye(4),
        "Q": Q_TABLE,
        "dt_s": DT_TABLE,
        "fov_radius_m": FOV_TABLE,
        "probability": P_TABLE,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        necessary_visitation_period(**args)  # type: ignore[arg-type]


def test_vectorised_equals_scalar() -> None:
    rng = np.random.default_rng(5)
    L = rng.normal(size=(25, 4, 4))
    P_batch = L @ L.transpose(0, 2, 1) + 0.01 * np.eye(4)
    P_batch[3] = np.diag([1e6, 1.0, 1.0, 1.0])  # one already beyond the FOV
    batch = necessary_visitation_periods(P_batch, Q_TABLE, DT_TABLE, 50.0, 0.9)
    single = [necessary_visitation_period(P, Q_TABLE, DT_TABLE, 50.0, 0.9) for P in P_batch]
    np.testing.assert_allclose(batch, single, rtol=1e-12)
    assert batch[3] == 0.0


def test_threshold_is_fov_squared_over_chi2_quantile() -> None:
    # (5.22) with the squared radius (docs/thesis-notes.md); chi2_2(0.95) = 5.99 as in the
    # thesis's example.
    assert position_variance_threshold_m2(200.0, 0.95) == pytest.approx(200.0**2 / 5.991, rel=1e-4)
    for p in (0.1, 0.5, 0.85, 0.999):
        # chi-square with 2 degrees of freedom: quantile -2 ln(1 - p)
        expected = 200.0**2 / (-2.0 * math.log1p(-p))
        assert position_variance_threshold_m2(200.0, p) == pytest.approx(expected, rel=1e-12)


def test_nvp_set_deadlines() -> None:
    P = table_covariance()
    track = TrackEstimate(7, (0.0, 0.0, 0.0, 0.0), tuple(P.ravel().tolist()))
    windows = nvp_set(100.0, [track], Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE)
    assert windows.t_s == 100.0
    (window,) = windows.windows
    assert window.target_id == 7 and window.probability == P_TABLE
    assert window.nvp_s == pytest.approx(180.6, abs=0.05)
    assert window.deadline_s == pytest.approx(100.0 + window.nvp_s)
    assert nvp_set(1.0, [], Q_TABLE, DT_TABLE, FOV_TABLE, P_TABLE).windows == ()


def test_a_cubic_solved_alone_is_solved_as_beside_three_roots() -> None:
    """Rows with one real root skip the trigonometric form unless a row of the batch has
    three: the same roots, to the bit, either way."""
    rng = np.random.default_rng(5)
    one = np.column_stack(
        [rng.uniform(1e-6, 1e-2, 50), *rng.uniform(0.0, 1.0, (2, 50)), -rng.uniform(1, 1e3, 50)]
    )
    three = np.array([[1.0, -6.0, 11.0, -6.0 + 1e-3]])  # roots near 1, 2 and 3
    alone = first_positive_roots(one)
    beside = first_positive_roots(np.vstack([one, three]))
    np.testing.assert_array_equal(alone, beside[:-1])
    assert beside[-1] == pytest.approx(1.0, abs=1e-2)


def test_the_model_solves_as_the_function() -> None:
    rng = np.random.default_rng(6)
    Q = np.diag([0.01, 0.02, 0.3, 0.4])
    noise = rng.normal(size=(20, 4, 4))
    P = np.einsum("kij,klj->kil", noise, noise) + 1e-3 * np.eye(4)
    model = NvpModel(Q, 0.1, 300.0, 0.9)
    periods, coefficients = model.periods(P)
    np.testing.assert_array_equal(periods, necessary_visitation_periods(P, Q, 0.1, 300.0, 0.9))
    np.testing.assert_array_equal(coefficients, nvp_cubic_coefficients(P, Q, 0.1, 300.0, 0.9))


@pytest.mark.parametrize("tracks", [1, 2, 5])
def test_a_few_tracks_solve_in_floats_as_in_arrays(tracks: int) -> None:
    """The float path gives the array path's NVPs to the bit, and says None (the caller then
    uses the arrays) only for cubics it leaves to them; a filter's covariances mostly take it."""
    rng = np.random.default_rng(tracks)
    model = NvpModel(np.diag([0.01, 0.02, 0.3, 0.4]), 0.1, 300.0, 0.9)
    taken = 0
    for _ in range(400):
        noise = rng.normal(size=(tracks, 4, 4)) * rng.choice([0.1, 1.0, 30.0, 300.0])
        P = np.einsum("kij,klj->kil", noise, noise) + 1e-3 * np.eye(4)
        few = model.periods_of_few(P.reshape(tracks, 16).tolist())
        periods, coefficients = model.periods(P)
        if few is None:
            continue
        taken += 1
        assert few[0] == periods.tolist()
        rising = (coefficients[:, :, 1] >= 0) & (coefficients[:, :, 2] >= 0)
        assert few[1] == np.any((coefficients[:, :, 3] >= 0) & rising, axis=1).tolist()
    assert taken > 100
    bank = KalmanBank(np.diag([0.01, 0.02, 0.3, 0.4]), np.eye(2), 0.1, (-5.0, 5.0))
    bank.step(0.0, [Detection(i, 100.0 * i, 0.0) for i in range(tracks)])
    for k in range(1, 300):
        bank.step(0.1 * k, [Detection(0, 1.0, 0.0)] if k % 50 == 0 else [])
        covariances = bank.covariances()
        few = model.periods_of_few(covariances.reshape(tracks, 16).tolist())
        assert few is not None and few[0] == model.periods(covariances)[0].tolist()


def test_the_float_path_checks_as_the_arrays() -> None:
    model = NvpModel(np.diag([0.01, 0.02, 0.3, 0.4]), 0.1, 300.0, 0.9)
    with pytest.raises(ValueError, match="non-finite"):
        model.periods_of_few([[math.nan] + [0.0] * 15])
    with pytest.raises(ValueError, match=r"negative variance on its diagonal: -2\.0"):
        model.periods_of_few([np.diag([1.0, 1.0, -2.0, 1.0]).ravel().tolist()])
