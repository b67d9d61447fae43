"""Root pytest configuration: only options that pytest requires at the root (the golden
update flag; benchmarks kept out of pytest-xdist's worker processes)."""


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="accept the current images as the new golden standards "
                          "(tests/golden; review the diffs first, see docs/golden_images.md)")


def _selects_benchmarks(markexpr: str) -> bool:
    return "benchmark" in (markexpr or "").replace("not benchmark", "")


import pytest  # noqa: E402


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    """Benchmarks measure time: they run in this one process, one after another, whatever
    ``-n`` the default options ask of pytest-xdist for the test suite."""
    if _selects_benchmarks(config.getoption("markexpr", "")) and \
            getattr(config.option, "numprocesses", None):
        config.option.numprocesses = 0
        config.option.dist = "no"
