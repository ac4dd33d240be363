"""simstack.campaign: the operations loop -- plan on the forecast, fly in the truth, re-plan at every surfacing.

The paper plans once and flies blind; pilots re-plan. A campaign keeps the
ocean the glider meets (the truth, the scenario's current) apart from what
the planner sees (a forecast), and flies each strategy leg by leg with the
real flight software until a GPS fix lies within the arrival radius.

- ``config``: campaign files (``load_campaign``), strategies;
- ``forecast``: forecast sources -- the truth with a seeded error model, or
  issued forecasts from any ``CurrentField`` factory (newest issued before now);
- ``planning``: A*TVE on the forecast from the last fix;
- ``strategies``: the leg's list and the mission files a pilot sends;
- ``loop``: the loop, the campaign folder, ``--resume``;
- ``report``: Markdown, the figure, one MCAP; ``cli``: ``simstack campaign``.
"""

# imported on first use, so that ``simstack campaign --help`` (and every other command, which
# registers its parser) does not pay for the planner's numba kernels: tests/test_cli_startup.py
_LAZY = {
    **dict.fromkeys(("CampaignConfig", "CampaignError", "Strategy", "load_campaign"), "simstack.campaign.config"),
    **dict.fromkeys(("EddyNoise", "Forecast", "ForecastCoverageError", "ForecastErrorField", "ForecastSource",
                     "Issue", "IssuedForecasts", "TruthWithError"), "simstack.campaign.forecast"),
    **dict.fromkeys(("CampaignFailed", "CampaignResult", "StrategyResult", "run_campaign"), "simstack.campaign.loop"),
}

__all__ = ["CampaignConfig", "CampaignError", "Strategy", "load_campaign", "EddyNoise", "Forecast",
           "ForecastCoverageError", "ForecastErrorField", "ForecastSource", "Issue", "IssuedForecasts",
           "TruthWithError", "CampaignFailed", "CampaignResult", "StrategyResult", "run_campaign"]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'simstack.campaign' has no attribute {name!r}")
