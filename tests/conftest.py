"""Settings shared by the whole suite."""
import inspect

import pytest
from hypothesis import settings

# Property tests run few examples on every run, the same ones each time (derandomised: a CI run fails
# only for a change, never for a draw); after changing a reader run
# ``pytest tests/readers --hypothesis-profile=thorough``, which draws anew and many more.
settings.register_profile("fast", max_examples=60, derandomize=True)
settings.register_profile("thorough", max_examples=2000)
settings.load_profile("fast")


@pytest.fixture
def selection_criteria(monkeypatch):
    """The criteria structure determination was asked for while the test ran (every call's)."""
    import sid.structure.determine as determine

    seen = []
    stepwise = determine.stepwise
    signature = inspect.signature(stepwise)

    def spy(*args, **kwargs):
        call = signature.bind(*args, **kwargs)
        call.apply_defaults()
        seen.append(call.arguments["criterion"])
        return stepwise(*args, **kwargs)

    monkeypatch.setattr(determine, "stepwise", spy)
    return seen
