import pytest

from softfall import load_scenario

from helpers import EXAMPLES


@pytest.fixture
def paper():
    return load_scenario(EXAMPLES / "paper.toml")
