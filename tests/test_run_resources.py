"""The run's memory estimate against the measured peak of traced allocations (tracemalloc)
of real generations: an upper bound, and not a wildly pessimistic one."""

import tracemalloc

import pytest

from optimizer import OptimizationRun, resolve_spec
from optimizer.resources import estimate_resources

MB = 1024 * 1024


def _peak_of_generations(spec, n: int = 2) -> int:
    run = OptimizationRun(spec)
    peak = 0
    for _ in range(n):
        tracemalloc.start()
        try:
            run.step()
            peak = max(peak, tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
    return peak


@pytest.mark.parametrize("data", [
    {"preset": "thesis", "algorithm": {"population": 1200, "generations": 2}},
    {"preset": "thesis-cycle", "algorithm": {"population": 96, "generations": 2}, "evaluation": {"samples": 48}},
    {"preset": "thesis", "algorithm": {"population": 40, "generations": 2}, "evaluation": {"samples": 24},
     "objectives": [{"name": "frequency", "mode": "cycle_min"}, {"name": "mass"}]},
    {"preset": "constructions", "algorithm": {"population": 64, "generations": 2}},
])
def test_the_memory_estimate_bounds_the_measured_peak(data):
    spec = resolve_spec(data)
    measured = _peak_of_generations(spec)
    est = estimate_resources(spec)
    print(f"{data['preset']}: measured {measured / MB:.1f} MB, estimated {est.memory_bytes / MB:.1f} MB")
    assert measured <= est.memory_bytes <= 4 * measured + 16 * MB


@pytest.mark.parametrize("data", [
    {"preset": "thesis-cycle", "algorithm": {"population": 32, "generations": 2}, "evaluation": {"samples": 48}},
    {"preset": "thesis", "algorithm": {"population": 16, "generations": 2}, "evaluation": {"samples": 24},
     "objectives": [{"name": "frequency", "mode": "cycle_min"}, {"name": "mass"}]},
    {"preset": "constructions", "algorithm": {"population": 32, "generations": 2},
     "design_space": {"proximal": {"members": [2, 16], "plies": [1, 64]}}},
])
def test_the_memory_estimate_bounds_the_numpy_path_too(monkeypatch, data):
    """The NumPy reference keeps per-pose matrices (SMG_KERNELS=numpy, read when estimating), and
    a mixed space's constructions are built at decoding: both bounded too."""
    monkeypatch.setenv("SMG_KERNELS", "numpy")
    spec = resolve_spec(data)
    measured = _peak_of_generations(spec)
    est = estimate_resources(spec)
    print(f"{data['preset']} (NumPy): measured {measured / MB:.1f} MB, estimated {est.memory_bytes / MB:.1f} MB")
    assert measured <= est.memory_bytes <= 4 * measured + 16 * MB


def test_the_estimate_names_what_to_lower():
    big_population = estimate_resources(resolve_spec({"preset": "thesis", "algorithm": {"population": 50_000}}))
    assert big_population.field == "algorithm.population" and big_population.memory_bytes > 50e9
    many_samples = estimate_resources(resolve_spec({"preset": "thesis-cycle", "algorithm": {"population": 1000},
                                                    "evaluation": {"samples": 10_000, "chunk": 1000}}))
    assert many_samples.field == "evaluation.samples" and many_samples.memory_bytes > 1e9
    assert estimate_resources(resolve_spec({"preset": "thesis"})).memory_bytes < 200 * MB
