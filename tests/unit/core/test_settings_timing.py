"""Timing settings that cannot be honoured are errors; ones that can, with floating-point
rounding in the span, are not."""
from __future__ import annotations

import math

import pytest

from cosim.core.errors import SettingError
from cosim.core.settings import SimulationSettings


@pytest.mark.parametrize("t_start, t_end, step, steps", [
    (0.0, 0.3, 0.1, 3), (0.1, 0.4, 0.1, 3), (0.0, 20.0, 1e-3, 20000), (1.0, 1.1, 1e-3, 100),
    (0.0, 1.0, 1.0, 1), (-2.0, 2.0, 0.5, 8),
])
def test_spans_the_step_divides_up_to_rounding(t_start, t_end, step, steps):
    settings = SimulationSettings.from_dict({"t_start": t_start, "t_end": t_end, "step": step})
    assert settings.steps == steps
    assert settings.t_start + settings.steps * settings.step == pytest.approx(t_end, abs=1e-12)


@pytest.mark.parametrize("values, words", [
    ({"t_end": 1.0, "step": 0.3}, "'step' 0.3 s does not divide t_end - t_start = 1 s "
                                  "(3.33333 steps)"),
    ({"t_end": 1.0003, "step": 0.001}, "or t_end = 1"),
    ({"t_end": 0.5, "step": 1.0}, "'step' 1 s is longer than the run (t_end - t_start = 0.5 s)"),
    ({"t_end": math.inf}, "'t_end' must be a finite number, got inf"),
    ({"t_start": -math.inf}, "'t_start' must be a finite number"),
    ({"rtol": math.inf}, "'rtol' must be a finite number"),
    ({"max_step": math.nan}, "'max_step' must be a finite number"),
    ({"record_every": 0}, "'record_every' must be >= 1"),
    ({"record_every": 2.5}, "'record_every' must be a whole number"),
])
def test_settings_that_cannot_be_honoured(values, words):
    with pytest.raises(SettingError) as raised:
        SimulationSettings.from_dict(values)
    assert words in str(raised.value)


def test_an_infinite_divergence_bound_means_only_nan_is_divergence():
    assert SimulationSettings.from_dict({"divergence_bound": math.inf}).divergence_bound == \
        math.inf


@pytest.mark.parametrize("steps, every, points", [(10, 1, 11), (10, 3, 5), (10, 5, 3),
                                                  (10, 10, 2), (10, 20, 2)])
def test_recorded_points(steps, every, points):
    settings = SimulationSettings(t_end=steps * 0.1, step=0.1, record_every=every)
    assert settings.recorded_points == points


def test_the_event_settings_have_defaults_and_are_checked():
    import pytest as _pytest

    from cosim.core.errors import SettingError
    from cosim.core.settings import SimulationSettings
    settings = SimulationSettings()
    assert (settings.event_tolerance, settings.max_event_iterations,
            settings.min_event_interval) == (1e-12, 100, 1e-12)
    assert SimulationSettings.from_dict({"event_tolerance": 1e-10}).event_tolerance == 1e-10
    for key, value in (("event_tolerance", 0.0), ("min_event_interval", -1.0),
                       ("max_event_iterations", 0)):
        with _pytest.raises(SettingError, match=key):
            SimulationSettings.from_dict({key: value})
