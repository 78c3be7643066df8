import pytest
from helpers import EXAMPLES

from softfall import load_scenario


@pytest.fixture
def paper():
    return load_scenario(EXAMPLES / "paper.toml")
