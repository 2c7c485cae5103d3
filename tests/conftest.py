import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import signal  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

# A test run started in the background of a script (`cmd &`) inherits SIGINT ignored, and so
# would every command the Ctrl-C tests start: their Ctrl-C would be lost and the tests would
# fail for the harness's sake. A handler of this process is reset to the default on exec.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
DEFAULT_MODEL = ROOT / "models" / "squirrel_cage_rotor.toml"


@pytest.fixture(scope="session")
def default_model():
    from exudyn_rotor import load_model
    return load_model(DEFAULT_MODEL)

DAMPED_CAGE_MODEL = ROOT / "tests" / "data" / "damped_cage_rotor.toml"


@pytest.fixture(scope="session")
def damped_cage_model():
    """A damped cage rotor with a fixed mode layout (independent of the calibrated default)."""
    from exudyn_rotor import load_model
    return load_model(DAMPED_CAGE_MODEL)
