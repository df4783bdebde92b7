"""Every shipped scenario passes the start-up check of every node it names."""

import pytest

from ship_bringup.scenario import load_scenario, packaged_scenarios
from ship_bringup.validate import validate


@pytest.mark.parametrize("name", sorted(packaged_scenarios()))
def test_shipped_scenario_is_valid(name, domain_id):
    scenario = load_scenario(name)
    assert "plant" in scenario.nodes
    validate(scenario, domain_id=domain_id)
