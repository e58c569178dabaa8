"""ParticleFilter's interface: filterpy names, Saver, reproducibility, keywords, errors."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from filterpy.common import Saver

from eigenwalk.errors import InputError
from eigenwalk.filters import (DegenerateWeightsError, LinearGaussianModel, ModelError,
                               ParticleFilter, UnivariateGrowthModel, effective_sample_size,
                               run_filter, sir_step)
from eigenwalk.filters.sir import normalise_log_weights


def random_walk(d: int = 2) -> LinearGaussianModel:
    return LinearGaussianModel(F=np.eye(d), Q=0.3 * np.eye(d), H=np.eye(d), R=0.5 * np.eye(d),
                               x0=np.zeros(d), P0=np.eye(d))


@pytest.fixture(scope="module")
def walk_data():
    model = random_walk()
    _, zs = model.simulate(12, rng=3)
    return model, zs


class Recorder:
    """A model that records the keywords the filter passes and checks row alignment.

    State (position, last increment): the transition adds a fresh increment e_i to the
    position and stores it, so x[:, 0] - x_prev[:, 0] == x[:, 1] (to round-off) holds row by row
    when x_prev is the pre-transition state of each row.
    """

    def __init__(self) -> None:
        self.ts: list[int] = []
        self.misaligned = 0
        self.calls = 0

    def initial(self, n, rng):
        return np.column_stack([rng.normal(size=n), np.zeros(n)])

    def transition(self, x, rng, *, t):
        self.ts.append(t)
        e = rng.normal(size=x.shape[0])
        return np.column_stack([x[:, 0] + e, e])

    def log_likelihood(self, x, z, x_prev):
        self.calls += 1
        if not np.allclose(x[:, 0] - x_prev[:, 0], x[:, 1], rtol=0, atol=1e-12):
            self.misaligned += 1
        return -0.5 * (z - x[:, 0]) ** 2 / 0.1


def test_x_prev_and_t_are_passed_and_aligned() -> None:
    model = Recorder()
    pf = ParticleFilter(model, 300, ess_threshold=1.0, rng=0)
    zs = [0.5, 1.0, 1.8, 2.0]
    for z in zs:
        pf.predict()
        pf.update(z)
        assert pf.resampled
        # a second update without a predict: x_prev must still be aligned after resampling
        pf.update(z)
    assert model.ts == [1, 2, 3, 4]
    assert model.calls == 8 and model.misaligned == 0
    assert pf.step == 4


def test_growth_model_gets_t() -> None:
    # The growth model's transition requires t; the filter must supply 1, 2, ... so that
    # its drift matches the model's own simulate().
    model = UnivariateGrowthModel()
    x_prev = np.full((5, 1), 2.0)

    class Deterministic(UnivariateGrowthModel):
        def initial(self, n, rng=None):
            return np.full((n, 1), 2.0)

        def transition(self, x, rng=None, *, t):
            return self.drift(x, t)

    pf = ParticleFilter(Deterministic(), 5, rng=0)
    pf.predict()
    np.testing.assert_allclose(pf.particles, model.drift(x_prev, 1))
    pf.predict()
    np.testing.assert_allclose(pf.particles, model.drift(model.drift(x_prev, 1), 2))


def test_attributes_follow_filterpy(walk_data) -> None:
    model, zs = walk_data
    pf = ParticleFilter(model, 2000, rng=1)
    assert pf.x.shape == (2,) and pf.P.shape == (2, 2)
    assert pf.log_likelihood == 0.0 and pf.log_evidence == 0.0 and pf.neff == 2000
    total = 0.0
    for z in zs:
        pf.predict()
        np.testing.assert_array_equal(pf.x, pf.x_prior)
        np.testing.assert_array_equal(pf.P, pf.P_prior)
        w = pf.weights
        np.testing.assert_allclose(pf.x_prior, w @ pf.particles)
        pf.update(z)
        np.testing.assert_array_equal(pf.x, pf.x_post)
        total += pf.log_likelihood
        assert pf.likelihood == pytest.approx(np.exp(pf.log_likelihood))
        assert 1.0 <= pf.neff <= 2000
        np.testing.assert_allclose(pf.weights.sum(), 1.0)
        np.testing.assert_allclose(np.exp(pf.log_weights), pf.weights)
        if pf.resampled:
            np.testing.assert_allclose(pf.weights, 1 / 2000)
            assert pf.neff < 1000
        else:
            np.testing.assert_array_equal(pf.ancestors, np.arange(2000))
            assert pf.neff >= 1000
    assert pf.log_evidence == pytest.approx(total)
    assert pf.n_particles == 2000 and pf.dim_x == 2 and pf.model is model
    with pytest.raises(ValueError):
        pf.particles[0, 0] = 1.0  # read-only view


def test_step_log_likelihood_is_the_weighted_evidence(walk_data) -> None:
    # log_likelihood = log sum_i w_i p(z | x_i) with the weights before the update,
    # computed here directly from the cloud.
    model, zs = walk_data
    pf = ParticleFilter(model, 500, ess_threshold=0.0, rng=2)
    for z in zs[:3]:
        pf.predict()
        w, x = pf.weights, np.array(pf.particles)
        expected = np.log(np.sum(w * np.exp(model.log_likelihood(x, z))))
        pf.update(z)
        assert pf.log_likelihood == pytest.approx(expected, rel=1e-12)
        assert not pf.resampled


def test_sir_step_equals_predict_update(walk_data) -> None:
    model, zs = walk_data
    n = 400
    pf = ParticleFilter(model, n, ess_threshold=1.0, rng=np.random.default_rng(5))
    rng = np.random.default_rng(5)
    particles = model.initial(n, rng)
    log_weights = np.full(n, -np.log(n))
    np.testing.assert_array_equal(pf.particles, particles)
    before = particles.copy()
    step = sir_step(model, particles, log_weights, zs[0], rng, ess_threshold=1.0)
    np.testing.assert_array_equal(particles, before)  # pure: inputs untouched
    pf.predict()
    pf.update(zs[0])
    np.testing.assert_array_equal(step.particles, pf.particles)
    np.testing.assert_array_equal(step.ancestors, pf.ancestors)
    assert step.resampled and pf.resampled
    assert step.log_likelihood == pf.log_likelihood
    assert step.neff == pf.neff
    # x_post is the weighted mean of the cloud before resampling
    np.testing.assert_allclose(pf.x_post, np.exp(step.predicted_log_weights) @ step.predicted)
    np.testing.assert_array_equal(step.particles, step.predicted[step.ancestors])


def test_batch_filter_and_run_filter_agree(walk_data) -> None:
    model, zs = walk_data
    a = ParticleFilter(model, 800, rng=7).batch_filter(zs)
    b = run_filter(ParticleFilter(model, 800, rng=7), zs)
    pf = ParticleFilter(model, 800, rng=7)
    manual = []
    for z in zs:
        pf.predict()
        pf.update(z)
        manual.append((pf.x, pf.P))
    for got in (a, b):
        assert got[0].shape == (12, 2) and got[1].shape == (12, 2, 2)
        np.testing.assert_array_equal(got[0], np.array([m for m, _ in manual]))
        np.testing.assert_array_equal(got[1], np.array([p for _, p in manual]))
    empty = ParticleFilter(model, 10, rng=0).batch_filter([])
    assert empty[0].shape == (0, 2) and empty[1].shape == (0, 2, 2)


def test_same_seed_same_output(walk_data) -> None:
    model, zs = walk_data
    runs = []
    for seed in (11, 11, 12):
        pf = ParticleFilter(model, 600, resample="stratified", rng=seed)
        means, covs = pf.batch_filter(zs)
        runs.append((means, covs, pf.log_evidence, np.array(pf.particles)))
    for x, y in zip(runs[0], runs[1]):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(runs[0][0], runs[2][0])


def test_saver_records_moments_without_copying_the_cloud(walk_data) -> None:
    model, zs = walk_data
    pf = ParticleFilter(model, 700, rng=4)
    saver = Saver(pf, ignore=ParticleFilter.SAVER_IGNORE)
    means, covs = pf.batch_filter(zs, saver=saver)
    saver.to_array()
    assert len(saver) == 12
    for name in ParticleFilter.SAVER_IGNORE:
        assert name not in saver.keys
    np.testing.assert_array_equal(saver.x, means)
    np.testing.assert_array_equal(saver.P, covs)
    np.testing.assert_array_equal(saver.x_post, means)
    assert saver.x_prior.shape == (12, 2)
    np.testing.assert_allclose(np.cumsum(saver.log_likelihood), saver.log_evidence)
    assert saver.log_evidence[-1] == pf.log_evidence
    # nothing sits in the instance dict, so Saver's deepcopy of it copies nothing
    assert pf.__dict__ == {}

    # Without ignore the clouds are kept per step, each that step's own array.
    pf = ParticleFilter(model, 50, ess_threshold=1.0, rng=4)
    saver = Saver(pf)
    pf.batch_filter(zs[:3], saver=saver)
    assert len(saver.particles) == 3
    assert not np.array_equal(saver.particles[0], saver.particles[2])
    np.testing.assert_array_equal(saver.particles[2], pf.particles)


def test_filterpy_style_resampler(walk_data) -> None:
    monte_carlo = pytest.importorskip("filterpy.monte_carlo")
    model, zs = walk_data
    state = np.random.get_state()
    try:
        np.random.seed(1)
        pf = ParticleFilter(model, 500, resample=monte_carlo.systematic_resample,
                            ess_threshold=1.0, rng=0)
        pf.batch_filter(zs[:4])
    finally:
        np.random.set_state(state)
    assert pf.resampled and pf.ancestors.shape == (500,)
    assert "systematic_resample" in repr(pf)


@pytest.mark.parametrize("n", [0, -3, 2.5, True, "10"])
def test_bad_particle_count(n) -> None:
    with pytest.raises(InputError, match="n_particles must be an integer >= 1"):
        ParticleFilter(random_walk(), n)


def test_counts_follow_the_package_rule_whole_floats_count() -> None:
    # n_particles=20.0 was refused while move's n_steps=2.0 and the tracker's
    # n_particles=20.0 were taken: one rule (_numbers.count) for all three
    model = LinearGaussianModel([[1.0]], [[0.1]], [[1.0]], [[0.5]], [0.0], [[1.0]])
    runs = []
    for n, steps in ((20.0, 2.0), (np.int64(20), 2)):
        pf = ParticleFilter(model, n, rng=0)
        assert type(pf.n_particles) is int and pf.n_particles == 20
        pf.predict()
        pf.update(0.2)
        runs.append((pf.move(0.2, steps, 0.1), pf.particles.copy()))
    assert runs[0][0] == runs[1][0]
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    for bad in (0, 1.5, True, "2"):
        with pytest.raises(InputError, match=f"n_steps must be an integer >= 1, got {bad!r}"):
            pf.move(0.2, bad, 0.1)


@pytest.mark.parametrize("model", [random_walk(1), UnivariateGrowthModel()],
                         ids=["LinearGaussianModel", "UnivariateGrowthModel"])
def test_simulate_takes_a_count_of_steps(model) -> None:
    # -1 was numpy's "negative dimensions", 2.5 a bare TypeError
    for bad in (-1, 2.5, True, "3", None):
        with pytest.raises(InputError, match=rf"n_steps of {type(model).__name__}.simulate "
                                             rf"must be an integer >= 0, got"):
            model.simulate(bad, rng=0)
    states, zs = model.simulate(3.0, rng=0)
    np.testing.assert_array_equal(states, model.simulate(3, rng=0)[0])
    assert states.shape[0] == zs.shape[0] == 3
    assert model.simulate(0, rng=0)[0].shape[0] == 0


def test_bad_arguments() -> None:
    model = random_walk()
    with pytest.raises(InputError, match="unknown resampler 'bogus'.*'systematic'"):
        ParticleFilter(model, 10, resample="bogus")
    with pytest.raises(InputError, match="ess_threshold"):
        ParticleFilter(model, 10, ess_threshold=1.5)
    with pytest.raises(TypeError, match="rng"):
        ParticleFilter(model, 10, rng="seed")
    with pytest.raises(TypeError, match="lacks the method.s. initial, transition, log_likelihood"):
        ParticleFilter(object(), 10)
    with pytest.raises(TypeError, match="lacks update"):
        run_filter(object.__new__(type("F", (), {"predict": 1, "x": 0, "P": 0})), [1])


class Broken:
    """A model whose outputs can be switched to wrong shapes or NaN."""

    def __init__(self, fault: str) -> None:
        self.fault = fault

    def initial(self, n, rng):
        return rng.normal(size=n) if self.fault == "initial" else rng.normal(size=(n, 2))

    def transition(self, x, rng):
        return x[:-1] if self.fault == "transition" else x + rng.normal(size=x.shape)

    def log_likelihood(self, x, z):
        ll = -0.5 * np.sum((x - z) ** 2, axis=1)
        if self.fault == "likelihood_shape":
            return ll[:, None]
        if self.fault == "nan":
            ll[3] = np.nan
        if self.fault == "posinf":
            ll[0] = np.inf
        if self.fault == "all_neginf":
            ll[:] = -np.inf
        return ll


def test_wrong_shapes_from_model() -> None:
    with pytest.raises(ModelError, match=r"Broken.initial\(20, rng\) returned shape \(20,\)"):
        ParticleFilter(Broken("initial"), 20)
    pf = ParticleFilter(Broken("transition"), 20, rng=0)
    with pytest.raises(ModelError, match=r"Broken.transition returned shape \(19, 2\)"):
        pf.predict()
    pf = ParticleFilter(Broken("likelihood_shape"), 20, rng=0)
    pf.predict()
    with pytest.raises(ModelError, match=r"Broken.log_likelihood returned shape \(20, 1\)"):
        pf.update(np.zeros(2))


@pytest.mark.parametrize("name", ["F", "Q", "H", "R"])
def test_filterpy_model_attributes_are_refused_not_ignored(name: str) -> None:
    # pf.R = ... would do nothing (the model holds the noise): say so instead.
    model = LinearGaussianModel(F=[[1.0]], Q=[[0.1]], H=[[1.0]], R=[[0.5]], x0=[0.0],
                                P0=[[1.0]])
    pf = ParticleFilter(model, 50, rng=0)
    with pytest.raises(AttributeError, match=f"no '{name}' to set: .*those of its model"):
        setattr(pf, name, np.eye(1))
    assert not hasattr(pf, name)
    assert name not in vars(pf)
    pf.label = "run 1"   # attributes of the user's own stay possible
    assert pf.label == "run 1"


class InPlace:
    """A random walk that adds its noise into the incoming cloud (returning it or a copy)."""

    def __init__(self, copy: bool) -> None:
        self.copy = copy

    def initial(self, n, rng):
        return rng.normal(size=(n, 2))

    def transition(self, x, rng):
        x += rng.normal(size=x.shape)
        return x.copy() if self.copy else x

    def log_likelihood(self, x, z):
        return -0.5 * np.sum((x - z) ** 2, axis=1)


@pytest.mark.parametrize("copy", [False, True])
def test_a_transition_that_writes_into_its_input_is_a_model_error(copy: bool) -> None:
    # Written into, the incoming cloud would no longer be the previous posterior.
    pf = ParticleFilter(InPlace(copy), 20, rng=0)
    pf.update(np.zeros(2))
    before = pf.particles.copy()
    with pytest.raises(ModelError, match=r"InPlace.transition needs to write into its input "
                                         r"at step 1 .*, which it gets read-only"):
        pf.predict()
    np.testing.assert_array_equal(pf.particles, before)
    cloud = np.zeros((5, 2))
    with pytest.raises(ModelError, match="x \\+ noise, not x \\+= noise"):
        sir_step(InPlace(copy), cloud, np.zeros(5), np.zeros(2), rng=0)
    assert not cloud.any() and cloud.flags.writeable    # the caller's array is untouched


class Static:
    """A static state (the transition returns its input): all is learned from the data."""

    def initial(self, n, rng):
        return rng.normal(size=(n, 1))

    def transition(self, x, rng):
        return x

    def log_likelihood(self, x, z):
        return -0.5 * (x[:, 0] - z) ** 2


def test_a_transition_may_return_its_input_unchanged() -> None:
    pf = ParticleFilter(Static(), 2000, rng=0)
    for z in (0.3, 0.5, 0.1):
        pf.predict()
        pf.update(z)
    # prior N(0, 1) and three unit-variance observations: posterior mean 0.9 / 4
    assert pf.x[0] == pytest.approx(0.9 / 4, abs=0.05)
    # and the cloud goes on as the caller's writable array, not the read-only view
    cloud = np.zeros((5, 1))
    step = sir_step(Static(), cloud, np.zeros(5), 0.3, rng=0, ess_threshold=0.0)
    assert step.predicted is cloud and step.predicted.flags.writeable


def test_a_transition_that_hands_its_input_to_native_code_is_told_to_copy() -> None:
    class Native(Static):
        def transition(self, x, rng):
            np.ctypeslib.as_ctypes(x)       # as a C function taking a double* would
            return x + rng.normal(size=x.shape)

    pf = ParticleFilter(Native(), 10, rng=0)
    with pytest.raises(ModelError, match="or copy x first where code it calls needs a "
                                         "writable buffer"):
        pf.predict()


class Folding(Static):
    """A random walk whose likelihood or transition density writes into its states."""

    def __init__(self, writes: str) -> None:
        self.writes = writes

    def transition(self, x, rng):
        return x + rng.normal(size=x.shape)

    def log_likelihood(self, x, z, x_prev):
        if self.writes == "x":
            x[:, 0] = np.abs(x[:, 0])        # a coordinate folded in place
        elif self.writes == "x_prev":
            x_prev[:] = 0.0
        return -0.5 * (x[:, 0] - z) ** 2

    def transition_log_density(self, x, x_prev):
        np.subtract(x, x_prev, out=x)
        return -0.5 * x[:, 0] ** 2


@pytest.mark.parametrize("writes", ["x", "x_prev"])
def test_a_likelihood_that_writes_into_its_states_is_a_model_error(writes: str) -> None:
    # Written into, the cloud would change under the views handed out (particles, the
    # arrays Saver recorded) and under the prior moments read later.
    pf = ParticleFilter(Folding(writes), 50, ess_threshold=0.0, rng=0)
    saver = Saver(pf)
    pf.predict()
    saver.save()
    handed, recorded = pf.particles, saver._DL["particles"][-1]
    before = handed.copy()
    with pytest.raises(ModelError, match=r"Folding.log_likelihood needs to write into its "
                                         r"input at step 1 .*, which it gets read-only: x "
                                         r"is the filter's cloud"):
        pf.update(0.5)
    np.testing.assert_array_equal(handed, before)
    np.testing.assert_array_equal(recorded, before)
    np.testing.assert_array_equal(pf.particles, before)
    assert pf.x_prior == pytest.approx(before.mean(axis=0))
    cloud = np.zeros((5, 1))
    with pytest.raises(ModelError, match=r"np.abs\(x\), not x\[:\] = np.abs\(x\)"):
        sir_step(Folding(writes), cloud, np.zeros(5), 0.5, rng=0)
    assert not cloud.any() and cloud.flags.writeable    # the caller's array is untouched


def test_a_transition_density_that_writes_into_its_states_is_a_model_error() -> None:
    pf = ParticleFilter(Folding("nothing"), 50, rng=0)
    pf.predict()
    pf.update(0.5)
    before = pf.particles.copy()
    with pytest.raises(ModelError, match=r"Folding.transition_log_density needs to write "
                                         r"into its input at step 1"):
        pf.move(0.5, step_std=0.1)
    np.testing.assert_array_equal(pf.particles, before)


@pytest.mark.parametrize("fault", ["nan", "posinf"])
def test_nan_log_likelihood_names_the_step(fault: str) -> None:
    pf = ParticleFilter(Broken(fault), 20, rng=0)
    pf.predict()
    pf.predict()
    with pytest.raises(ModelError, match="at step 2 .first at particle"):
        pf.update(np.zeros(2))


@pytest.mark.parametrize("kind", ["complex", "bool", "text", "ragged"])
def test_log_likelihoods_that_are_no_real_numbers_are_model_errors(kind: str) -> None:
    # cast to float, complex lost its imaginary part (with a ComplexWarning only), bool
    # was read as 0/1, text was parsed, a ragged list gave numpy's bare ValueError
    class NotReal(Static):
        def log_likelihood(self, x, z):
            ll = -0.5 * (x[:, 0] - z) ** 2
            return {"complex": ll + 1j, "bool": ll > -1, "text": ll.astype(str),
                    "ragged": [[0.0]] + [0.0] * (x.shape[0] - 1)}[kind]

    dtype = {"complex": "complex128", "bool": "bool", "text": "<U"}.get(kind)
    pf = ParticleFilter(NotReal(), 10, rng=0)
    pf.predict()
    pf.predict()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ModelError, match="NotReal.log_likelihood's output at step 2 must "
                           + (f"hold real numbers, got dtype {dtype}" if dtype else
                              "be an array of real numbers; got nested sequences")):
            pf.update(0.3)
        with pytest.raises(ModelError, match="NotReal.log_likelihood's output at step 4"):
            sir_step(NotReal(), np.zeros((3, 1)), np.zeros(3), 0.3, rng=0, t=4)


def test_all_minus_inf_raises_and_leaves_state() -> None:
    pf = ParticleFilter(Broken("all_neginf"), 20, rng=0)
    pf.predict()
    particles, log_evidence = np.array(pf.particles), pf.log_evidence
    with pytest.raises(DegenerateWeightsError, match="step 1") as excinfo:
        pf.update(np.zeros(2))
    assert excinfo.value.step == 1
    np.testing.assert_array_equal(pf.particles, particles)
    assert pf.log_evidence == log_evidence
    assert np.all(np.isfinite(pf.x))


class HalfRuledOut(Static):
    """States 0, 1, ...; those below 2 are impossible (log-likelihood -inf)."""

    def initial(self, n, rng):
        return np.arange(n, dtype=float)[:, None]

    def log_likelihood(self, x, z):
        return np.where(x[:, 0] < 2, -np.inf, 0.0)


def test_a_resampler_that_picks_a_particle_of_weight_zero_is_refused() -> None:
    # picked, the impossible particle came back with weight 1/N
    def first_two(weights):
        return np.arange(len(weights)) % 2

    pf = ParticleFilter(HalfRuledOut(), 4, resample=first_two, ess_threshold=1.0, rng=0)
    before = pf.particles.copy()
    with pytest.raises(InputError, match=r"resampler first_two returned index 0 \(at "
                                         r"position 0\), a particle of weight 0"):
        pf.update(0.0)
    np.testing.assert_array_equal(pf.particles, before)
    np.testing.assert_array_equal(pf.weights, np.full(4, 0.25))
    with pytest.raises(InputError, match=r"resampler <lambda> returned index 1 \(at "
                                         r"position 3\)"):
        sir_step(HalfRuledOut(), np.arange(4.0)[:, None], np.zeros(4), 0.0, rng=0,
                 resample=lambda w, rng: np.array([2, 3, 3, 1]), ess_threshold=1.0)
    # particles of positive weight only: accepted
    pf = ParticleFilter(HalfRuledOut(), 4, resample=lambda w: np.array([2, 3, 3, 2]),
                        ess_threshold=1.0, rng=0)
    pf.update(0.0)
    np.testing.assert_array_equal(pf.particles[:, 0], [2, 3, 3, 2])


def test_some_minus_inf_particles_are_dropped() -> None:
    class HalfImpossible:
        def initial(self, n, rng):
            return rng.normal(size=(n, 1))

        def transition(self, x, rng):
            return x + 0.1 * rng.normal(size=x.shape)

        def log_likelihood(self, x, z):
            return np.where(x[:, 0] > 0, 0.0, -np.inf)

    pf = ParticleFilter(HalfImpossible(), 1000, ess_threshold=1.0, rng=0)
    pf.predict()
    pf.update(0.0)
    assert np.all(pf.particles[:, 0] > 0)
    assert np.isfinite(pf.log_likelihood) and pf.log_likelihood == pytest.approx(np.log(0.5),
                                                                                 abs=0.1)


def test_resampler_returning_garbage() -> None:
    model = random_walk()
    pf = ParticleFilter(model, 30, resample=lambda w, rng: np.arange(29), ess_threshold=1.0,
                        rng=0)
    pf.predict()
    with pytest.raises(InputError, match=r"returned shape \(29,\); expected \(30,\)"):
        pf.update(np.zeros(2))


def test_linear_gaussian_model_validation() -> None:
    good = dict(F=np.eye(2), Q=np.eye(2), H=np.eye(2), R=np.eye(2), x0=np.zeros(2),
                P0=np.eye(2))
    LinearGaussianModel(**good)
    cases = [
        ({"F": np.ones((2, 3))}, "F must be square"),
        ({"Q": np.eye(3)}, "Q must be a 2x2 matrix"),
        ({"Q": np.array([[1.0, 0.0], [0.0, -1.0]])}, "Q must be positive semi-definite"),
        ({"Q": np.array([[1.0, 0.5], [0.0, 1.0]])}, "Q must be symmetric"),
        ({"H": np.ones((1, 3))}, "H must be a \\?x2 matrix"),
        ({"R": np.zeros((2, 2))}, "R must be positive definite"),
        # asymmetric by 5e-9, below np.allclose's absolute tolerance 1e-8
        ({"R": [[1e-9, 5e-9], [0.0, 1e-9]]}, "R must be symmetric"),
        ({"R": [[1.0, 0.5], [0.0, 1.0]]}, "R must be symmetric"),
        ({"x0": np.zeros(3)}, r"x0 must have shape \(2,\)"),
        ({"x0": [0.0, np.nan]}, r"x0 must be finite, got \[0.0, nan\]"),
        ({"x0": [[np.inf], [0.0]]}, r"x0 must be finite, got \[inf, 0.0\]"),
        ({"P0": np.full((2, 2), np.nan)}, "P0 must be finite"),
        # taken as 0 and 1, as the real part, or a bare numpy error
        ({"F": np.eye(2, dtype=bool)}, "F must hold real numbers, got dtype bool"),
        ({"Q": np.eye(2) + 0j}, "Q must hold real numbers, got dtype complex"),
        ({"x0": ["0", "1"]}, "x0 must hold real numbers, got dtype <U1"),
        ({"x0": [True, False]}, "x0 must hold real numbers, got dtype bool"),
    ]
    for change, message in cases:
        with pytest.raises(InputError, match=message):
            LinearGaussianModel(**{**good, **change})
    model = LinearGaussianModel(**good)
    with pytest.raises(InputError, match=r"observation z must have 2 element\(s\)"):
        model.log_likelihood(np.zeros((4, 2)), np.zeros(3))
    singular = LinearGaussianModel(**{**good, "Q": np.diag([1.0, 0.0])})
    assert singular.transition(np.zeros((3, 2)), rng=0)[:, 1].tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(InputError, match="Q .for transition_log_density. must be positive"):
        singular.transition_log_density(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(InputError, match="sigma_v must be a positive number"):
        UnivariateGrowthModel(sigma_v=0.0)
    # True was taken as 1.0, "3" and None were numpy's TypeError
    for name in ("sigma_v", "sigma_w", "sigma_0"):
        for bad in (True, "3", None, np.nan, -1.0):
            with pytest.raises(InputError, match=f"{name} must be a positive number, got "
                                                 f"{re.escape(repr(bad))}"):
                UnivariateGrowthModel(**{name: bad})
    assert UnivariateGrowthModel(sigma_v=np.float64(2.0), sigma_w=3).sigma_w == 3.0


def test_weight_helpers() -> None:
    with np.errstate(divide="ignore"):
        lw = np.log(np.array([0.2, 0.0, 0.5, 0.3])) + 7.0
    normalised, total = normalise_log_weights(lw)
    np.testing.assert_allclose(np.exp(normalised), [0.2, 0.0, 0.5, 0.3], rtol=1e-12)
    assert total == pytest.approx(7.0)
    assert effective_sample_size(lw) == pytest.approx(1 / (0.04 + 0.25 + 0.09))
    assert effective_sample_size(np.zeros(50)) == pytest.approx(50)
    normalised, total = normalise_log_weights(np.full(3, -np.inf))
    assert total == -np.inf and np.all(normalised == -np.inf)
    # no weight at all has no effective sample size (it was NaN)
    for bad in ([-np.inf, -np.inf], [np.nan, 0.0], [np.inf, 0.0], []):
        with pytest.raises(InputError, match="finite maximum"):
            effective_sample_size(bad)


def test_resamplers_that_are_not_hashable_or_named() -> None:
    # The filter compares a resampler with its own by identity (a dataclass with __eq__
    # is unhashable) and names it in repr without assuming a __name__.
    import functools
    from dataclasses import dataclass

    from eigenwalk.filters.resampling import stratified, systematic

    @dataclass
    class Shifted:
        def __call__(self, weights, rng):
            return systematic(weights, rng)

    model = LinearGaussianModel([[1.0]], [[0.1]], [[1.0]], [[0.5]], [0.0], [[1.0]])
    pf = ParticleFilter(model, 50, resample=Shifted(), ess_threshold=1.0, rng=0)
    twin = ParticleFilter(model, 50, resample="systematic", ess_threshold=1.0, rng=0)
    for f in (pf, twin):
        f.predict()
        f.update(np.array([0.3]))
    assert pf.resampled
    np.testing.assert_array_equal(pf.ancestors, twin.ancestors)
    assert "Shifted()" in repr(pf)
    partial = ParticleFilter(model, 50, resample=functools.partial(stratified), rng=0)
    assert "functools.partial" in repr(partial)


@pytest.mark.parametrize("threshold", ["half", None, 1.5])
def test_ess_threshold_must_be_a_fraction(threshold) -> None:
    model = LinearGaussianModel([[1.0]], [[0.1]], [[1.0]], [[0.5]], [0.0], [[1.0]])
    with pytest.raises(InputError, match=f"ess_threshold must be in .0, 1.*got {threshold!r}"):
        ParticleFilter(model, 10, ess_threshold=threshold)


def test_weights_below_1e150_of_the_largest_are_exactly_zero() -> None:
    # The documented cut: weight ratios from 1e-150 up are kept exactly, smaller ones and
    # -inf log-weights give 0; the log-weights stay exact and the total and the ESS are
    # those of the exact weights (math.fsum of the exact exponentials).
    from eigenwalk.filters.sir import Weights

    log_ratios = np.array([0.0, -1.0, -340.0, -346.0, -400.0, -800.0, -np.inf, -3.0])
    weights = Weights.from_log(log_ratios + 12.5)
    exact = np.exp(log_ratios)
    kept = log_ratios >= np.log(1e-150)
    np.testing.assert_array_equal(weights.w[~kept], 0.0)
    np.testing.assert_allclose(weights.w[kept], exact[kept], rtol=1e-14)
    assert weights.w[2] > 0.0
    np.testing.assert_array_equal(weights.log_w, log_ratios)
    total = math.fsum(exact)
    assert weights.log_mass + 12.5 == pytest.approx(12.5 + math.log(total), rel=1e-15)
    assert weights.ess() == pytest.approx(total ** 2 / math.fsum(exact ** 2), rel=1e-14)


def test_tiny_weights_are_zero_but_log_weights_exact() -> None:
    # A particle 720 nats below the best has weight exp(-720) ~ 1e-313 (subnormal): its
    # weight is flushed to 0 (so it is never resampled), its log-weight is kept exactly.
    class Fixed:
        def initial(self, n, rng):
            return np.arange(n, dtype=float)[:, None]

        def transition(self, x, rng):
            return x

        def log_likelihood(self, x, z):
            return np.where(x[:, 0] == 0, -720.0, 0.0)

    pf = ParticleFilter(Fixed(), 4, ess_threshold=0.0, rng=0)
    pf.update(0.0)
    assert pf.weights[0] == 0.0
    np.testing.assert_allclose(pf.weights[1:], 1 / 3)
    assert pf.log_weights[0] == pytest.approx(-720.0 - np.log(3), rel=1e-12)


def test_the_mean_does_not_depend_on_the_blas_thread_count():
    """OpenBLAS splits dot products of more than 10^4 terms across its threads: a BLAS mean
    of 12000 one-dimensional particles differed in its last bits between 1 and 2 threads."""
    import os
    import subprocess
    import sys

    script = (
        "import numpy as np\n"
        "from eigenwalk.filters import ParticleFilter, UnivariateGrowthModel\n"
        "pf = ParticleFilter(UnivariateGrowthModel(), 12000, rng=3)\n"
        "pf.update(np.array([0.4]))\n"
        "print(pf.x.tobytes().hex())\n")
    outputs = set()
    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads}
        done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              env=env, check=True)
        outputs.add(done.stdout)
    assert len(outputs) == 1


class _RuledOut:
    """A random walk whose transition marks states left of 0 as NaN, with likelihood -inf."""

    def initial(self, n, rng):
        return rng.uniform(0.5, 1.5, (n, 1))

    def transition(self, x, rng):
        y = x + rng.normal(size=x.shape)
        return np.where(y > 0, y, np.nan)

    def log_likelihood(self, x, z):
        return np.where(np.isnan(x[:, 0]), -np.inf, -0.5 * (z - x[:, 0]) ** 2)


def test_moments_skip_ruled_out_particles_of_weight_zero() -> None:
    pf = ParticleFilter(_RuledOut(), 2000, ess_threshold=0.0, rng=0)
    pf.predict()
    pf.update(1.0)
    x, w = pf.particles[:, 0], pf.weights
    assert np.isnan(x).any()
    keep = w > 0
    # an independent weighted mean and variance over the particles that carry weight
    mean = np.sum(w[keep] * x[keep]) / np.sum(w[keep])
    var = np.sum(w[keep] * (x[keep] - mean) ** 2) / np.sum(w[keep])
    np.testing.assert_allclose(pf.x, [mean], rtol=1e-12)
    np.testing.assert_allclose(pf.P, [[var]], rtol=1e-10)
    np.testing.assert_allclose(pf.x_post, [mean], rtol=1e-12)


@pytest.mark.parametrize("hooks", [False, True])
def test_ruled_out_states_that_still_carry_weight_give_nan_prior_moments(hooks: bool) -> None:
    # before the update the ruled-out states carry their prior weight: the prior's moments
    # are undefined (NaN), an identity x_mean_fn is not blamed for their NaN, and Saver,
    # which reads x_prior and P_prior after every update, records through them
    from filterpy.common import Saver

    kw = {"x_mean_fn": lambda p, w: w @ p, "residual_x": lambda p, m: p - m} if hooks else {}
    pf = ParticleFilter(_RuledOut(), 200, ess_threshold=0.0, rng=0, **kw)
    pf.predict()
    assert np.isnan(pf.particles[:, 0]).any()
    for moment in ("x_prior", "P_prior", "x", "P"):
        assert np.isnan(getattr(pf, moment)).all(), moment
    pf.update(1.0)          # weighs them 0: the posterior moments exist
    x, keep = pf.particles[:, 0], pf.weights > 0
    np.testing.assert_allclose(pf.x_post, [np.sum(pf.weights[keep] * x[keep])], rtol=1e-12)
    saver = Saver(pf, ignore=ParticleFilter.SAVER_IGNORE)
    pf.batch_filter([1.2, 0.9], saver=saver)
    assert np.isfinite(np.asarray(saver.x)).all() and np.isnan(np.asarray(saver.x_prior)).all()


class _Careless(_RuledOut):
    """Marks states NaN but gives them a finite likelihood: they keep weight after the
    update."""

    def log_likelihood(self, x, z):
        return np.zeros(x.shape[0])


@pytest.mark.parametrize("hooks", [False, True])
def test_non_finite_states_that_keep_weight_after_the_update_are_named(hooks: bool) -> None:
    # a NaN posterior mean, or an identity x_mean_fn blamed for the states' NaN
    kw = {"x_mean_fn": lambda p, w: w @ p, "residual_x": lambda p, m: p - m} if hooks else {}
    pf = ParticleFilter(_Careless(), 200, ess_threshold=0.0, rng=0, **kw)
    pf.predict()
    pf.update(1.0)
    culprits = np.flatnonzero(np.isnan(pf.particles[:, 0]))
    assert culprits.size
    message = (rf"{culprits.size} particle\(s\) of positive weight hold non-finite states at "
               rf"step 1 \(first: particle {culprits[0]}, state \[nan\]\)")
    for moment in ("x_post", "P_post", "x", "P"):
        with pytest.raises(ModelError, match=message):
            getattr(pf, moment)


def test_sir_step_refuses_an_empty_cloud(walk_data) -> None:
    # it said "log_weights must have a finite maximum, got nan"
    model, zs = walk_data
    with pytest.raises(InputError, match=r"sir_step needs at least one particle \(N >= 1\), "
                                         r"got particles of shape \(0, 2\)"):
        sir_step(model, np.zeros((0, 2)), np.zeros(0), zs[0], rng=0)


def test_sir_step_takes_none_as_a_missing_measurement(walk_data) -> None:
    model, _ = walk_data
    x = model.initial(50, np.random.default_rng(1))
    lw = np.random.default_rng(2).normal(size=50)
    step = sir_step(model, x, lw, None, np.random.default_rng(3))
    np.testing.assert_array_equal(step.predicted, model.transition(x, np.random.default_rng(3)))
    np.testing.assert_array_equal(step.particles, step.predicted)
    np.testing.assert_allclose(step.log_weights, lw - np.log(np.sum(np.exp(lw))), atol=1e-12)
    assert step.log_likelihood == 0.0 and not step.resampled
    w = np.exp(lw)
    assert step.neff == pytest.approx(w.sum() ** 2 / np.sum(w * w), rel=1e-12)


@pytest.mark.parametrize("z", [[np.nan, 0.0], [0.1, np.inf]])
def test_models_refuse_observations_that_are_not_finite(z) -> None:
    with pytest.raises(InputError, match="missing measurement is None"):
        random_walk().log_likelihood(np.zeros((3, 2)), z)
    with pytest.raises(InputError, match="finite"):
        UnivariateGrowthModel().log_likelihood(np.zeros((3, 1)), np.inf)


def test_states_that_are_not_real_numbers_are_refused() -> None:
    class Complex:
        def initial(self, n, rng):
            return np.zeros((n, 1), dtype=complex)

        def transition(self, x, rng):
            return x + 1j

        def log_likelihood(self, x, z):
            return np.zeros(len(x))

    with pytest.raises(ModelError, match="Complex.initial returned states of dtype complex"):
        ParticleFilter(Complex(), 5, rng=0)

    class LaterComplex(Complex):
        def initial(self, n, rng):
            return np.zeros((n, 1))

    pf = ParticleFilter(LaterComplex(), 5, rng=0)
    with pytest.raises(ModelError, match="transition returned states of dtype complex.* step 1"):
        pf.predict()

    class Switches(LaterComplex):
        # True and False were taken as the numbers 1 and 0
        def initial(self, n, rng):
            return np.zeros((n, 1), dtype=bool)

    with pytest.raises(ModelError, match="Switches.initial returned states of dtype bool"):
        ParticleFilter(Switches(), 5, rng=0)


def test_moments_cannot_be_set_or_written_into(walk_data) -> None:
    model, zs = walk_data
    pf = ParticleFilter(model, 100, rng=0)
    pf.predict()
    pf.update(zs[0])
    for name in ParticleFilter.MOMENTS:
        with pytest.raises(AttributeError, match=f"{name} cannot be set.*model.initial"):
            setattr(pf, name, np.zeros(2))
    before = np.array(pf.x)
    with pytest.raises(ValueError, match="read-only"):
        pf.x[0] = 100.0
    with pytest.raises(ValueError, match="read-only"):
        pf.P[0, 0] = 100.0
    np.testing.assert_array_equal(pf.x, before)


def test_run_filter_passes_keywords_to_an_extended_kalman_filter(walk_data) -> None:
    from filterpy.kalman import ExtendedKalmanFilter

    model, zs = walk_data

    def make():
        ekf = ExtendedKalmanFilter(dim_x=2, dim_z=2)
        ekf.F, ekf.Q, ekf.R, ekf.P = model.F, model.Q, model.R, model.P0.copy()
        ekf.x = model.x0.reshape(2, 1).copy()
        return ekf

    def jacobian(x):
        return model.H

    def measure(x):
        return model.H @ x

    # filterpy's EKF wants column-vector observations, as its x is a column
    columns = zs.reshape(len(zs), 2, 1)
    means, covs = run_filter(make(), columns, update_kw=dict(HJacobian=jacobian, Hx=measure))
    # filterpy's own loop as the reference
    ekf = make()
    for z, mean, cov in zip(columns, means, covs):
        ekf.predict()
        ekf.update(z, HJacobian=jacobian, Hx=measure)
        np.testing.assert_allclose(mean, ekf.x.ravel(), rtol=1e-12)
        np.testing.assert_allclose(cov, ekf.P, rtol=1e-12)


def test_batch_filter_passes_keywords_to_the_model() -> None:
    class Controlled:
        def initial(self, n, rng):
            return np.zeros((n, 1))

        def transition(self, x, rng, *, u):
            return x + u

        def log_likelihood(self, x, z, *, scale):
            return -0.5 * ((z - x[:, 0]) / scale) ** 2

    pf = ParticleFilter(Controlled(), 10, rng=0)
    means, _ = pf.batch_filter([1.0, 2.0, 3.0], predict_kw={"u": 2.0}, update_kw={"scale": 1.0})
    np.testing.assert_allclose(means[:, 0], [2.0, 4.0, 6.0])


def test_saver_ignore_list_takes_a_model_that_is_a_sequence() -> None:
    from typing import NamedTuple

    class Walk(NamedTuple):
        step: float = 0.3

        def initial(self, n, rng):
            return rng.normal(size=(n, 1))

        def transition(self, x, rng):
            return x + self.step * rng.normal(size=x.shape)

        def log_likelihood(self, x, z):
            return -0.5 * (z - x[:, 0]) ** 2

    pf = ParticleFilter(Walk(), 50, rng=0)
    saver = Saver(pf, ignore=ParticleFilter.SAVER_IGNORE)
    pf.batch_filter([0.1, 0.2, 0.3], saver=saver)
    saver.to_array()
    assert saver.x.shape == (3, 1) and "model" not in saver.keys


def test_degenerate_weights_message_counts_the_weighted_particles() -> None:
    class Switch:
        calls = 0

        def initial(self, n, rng):
            return np.zeros((n, 1))

        def transition(self, x, rng):
            return x

        def log_likelihood(self, x, z):
            self.calls += 1
            first = np.array([0.0, -np.inf, -np.inf, -np.inf])
            return first if self.calls == 1 else np.array([-np.inf, 0.0, 0.0, 0.0])

    pf = ParticleFilter(Switch(), 4, ess_threshold=0.0, rng=0)
    pf.update(0.0)
    with pytest.raises(DegenerateWeightsError, match="every one of the 1 particles of positive "
                                                     "weight has log-likelihood -inf"):
        pf.update(0.0)


def test_normalise_log_weights_refuses_nan_and_plus_inf() -> None:
    for bad in ([0.0, np.nan], [np.inf, 0.0]):
        with pytest.raises(InputError, match="NaN or \\+inf"):
            normalise_log_weights(np.array(bad))


def test_linear_gaussian_model_takes_a_scalar_x0_for_one_dimension() -> None:
    model = LinearGaussianModel(F=1.0, Q=0.1, H=1.0, R=0.5, x0=2.0, P0=1.0)
    np.testing.assert_array_equal(model.x0, [2.0])
