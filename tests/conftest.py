"""Suite-wide settings. Under CI (CI=true) hypothesis runs derandomized: the same examples
every run, so a submission is judged on the code and not on the draw; exploration with fresh
random examples happens on every developer run (and the examples it finds are kept in
.hypothesis/ and replayed)."""
import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
