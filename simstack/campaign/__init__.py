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

from simstack.campaign.config import CampaignConfig, CampaignError, Strategy, load_campaign
from simstack.campaign.forecast import (EddyNoise, Forecast, ForecastCoverageError, ForecastErrorField,
                                        ForecastSource, Issue, IssuedForecasts, TruthWithError)
from simstack.campaign.loop import CampaignFailed, CampaignResult, StrategyResult, run_campaign

__all__ = ["CampaignConfig", "CampaignError", "Strategy", "load_campaign", "EddyNoise", "Forecast",
           "ForecastCoverageError", "ForecastErrorField", "ForecastSource", "Issue", "IssuedForecasts",
           "TruthWithError", "CampaignFailed", "CampaignResult", "StrategyResult", "run_campaign"]
