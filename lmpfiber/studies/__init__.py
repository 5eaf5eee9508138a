"""Ensemble studies: a study file (TOML) -> statepoints -> Dask tasks -> a resumable store.

:mod:`.spec` (the study file), :mod:`.statepoint` (a statepoint and its id), :mod:`.store`
(the store's layout and the state of its samples), :mod:`.claims` (atomic claims on records),
:mod:`.task` (one sample as a Dask task), :mod:`.cost` (the cost model), :mod:`.runner`
(the cluster, the pending tasks, the run), :mod:`.progress` (the progress bar).
"""

from .claims import STALE_AFTER, Claim, Owner, claim, is_stale
from .cost import CALIBRATION, CostModel, PowerLaw, makespan, measured_samples, write_calibration
from .progress import StudyProgress
from .runner import dask_client, pending, run_study, worker_threads
from .spec import Study, load_study, parse_seeds, study_from_dict
from .statepoint import Statepoint
from .store import SampleState, Store
from .task import STATUSES, Outcome, Task, run_task

__all__ = ["STALE_AFTER", "Claim", "Owner", "claim", "is_stale", "CALIBRATION", "CostModel",
           "PowerLaw", "makespan", "measured_samples", "write_calibration", "StudyProgress",
           "dask_client", "pending", "run_study", "worker_threads", "Study", "load_study",
           "parse_seeds", "study_from_dict", "Statepoint", "SampleState", "Store", "STATUSES",
           "Outcome", "Task", "run_task"]
