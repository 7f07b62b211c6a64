import pytest

from rheo.core import scene


@pytest.fixture
def seed_scene():
    """The bundled seed Couette cell (cooperative model, Table 7.1 U = 54 mm/s fit)."""
    return scene.load(scene.default_path())
