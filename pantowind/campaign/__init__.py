"""pantowind.campaign: campaign files, jobs and seeds, the resumable runner, the HDF5 store.

```python
campaign = load_campaign("campaigns/smoke.toml")        # validated in full -> Campaign
jobs = expand_jobs(campaign)                            # [Job(job_id, wind_speed_mps, ...)]
summary = run_campaign(campaign, out_dir, n_jobs=2)     # resumable -> RunSummary
store = open_store(out_dir)                             # read-only view
store.jobs(); store.load_result(job_id); store.load_statistics(job_id)
```
File reference, running, resuming and scale-out: ``docs/campaigns.md``.
"""

from ._executor import DynamicsExecutor, JobExecutor
from ._jobs import Job, campaign_variants, expand_jobs, job_id, job_seed
from ._runner import PlannedJob, RunSummary, plan, run_campaign
from ._schema import (
    DEFAULT_VARIANT,
    VARIANT_TABLES,
    Campaign,
    StoppingSettings,
    Variant,
    WindAxes,
    load_campaign,
)
from ._sequential import PlanRange, plan_range
from ._store import JobOutcome, Store, open_store

__all__ = [
    "DEFAULT_VARIANT",
    "VARIANT_TABLES",
    "Campaign",
    "DynamicsExecutor",
    "Job",
    "JobExecutor",
    "JobOutcome",
    "PlanRange",
    "PlannedJob",
    "RunSummary",
    "StoppingSettings",
    "Store",
    "Variant",
    "WindAxes",
    "campaign_variants",
    "expand_jobs",
    "job_id",
    "job_seed",
    "load_campaign",
    "open_store",
    "plan",
    "plan_range",
    "run_campaign",
]
