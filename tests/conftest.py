"""Settings shared by the whole suite."""
from hypothesis import settings

# Property tests run few examples on every run (the shrinker still finds the smallest failure); after
# changing a reader run ``pytest tests/readers --hypothesis-profile=thorough``.
settings.register_profile("fast", max_examples=60)
settings.register_profile("thorough", max_examples=2000)
settings.load_profile("fast")
