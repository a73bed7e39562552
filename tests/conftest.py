"""Shared test settings."""

import os

from hypothesis import settings

# On CI the property tests draw the same examples every run, so a red build is reproducible
# and a busy machine cannot fail it on a draw a quiet one missed; locally they keep exploring.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI") == "true":
    settings.load_profile("ci")
