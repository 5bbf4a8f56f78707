"""Event triggers: when does the controller send a new input to the plant?

``switching`` is the paper's (Eqs. (20)-(22)); the other modes compare with it or go beyond it
(docs/choices.md). The package, module by module:

* :mod:`~auv_formation.triggers.registry`: every mode's name, code and family (the only list
  of mode names: the configuration, the command line and the sweep read it);
* :mod:`~auv_formation.triggers.layout`: the index tables of the constants ``tc`` and the
  memory ``tstate`` of a follower's trigger;
* :mod:`~auv_formation.triggers.channel`: the per-channel rules ((20)-(22), ``relative``,
  ``fixed``, ``synchronous``, ``time``);
* :mod:`~auv_formation.triggers.message`: the whole-message rules (``vector``, ``integral``,
  ``dynamic``, ``lyapunov``) and their law-derived tolerances;
* :mod:`~auv_formation.triggers.filter`: the input filter every rule may see the law through;
* :mod:`~auv_formation.triggers.dispatch`: the one rule kernel the controller calls after
  the filter (:func:`~auv_formation.triggers.dispatch.rule_row`), which picks the rule by
  code;
* :mod:`~auv_formation.triggers.params`: the constants of every follower as arrays.

Importing the package is light (no kernel module is loaded: the command line reads the
registry); the kernels are imported from their modules. Adding a rule: docs/extending.md.
"""

from auv_formation.triggers.layout import TRIGGER_CONSTANTS, TRIGGER_STATE
from auv_formation.triggers.params import TriggerDecision, TriggerParams
from auv_formation.triggers.registry import (
    ALL_MODES,
    MESSAGE_MODES,
    MODE_CODES,
    RULES,
    TRIGGER_MODES,
)

__all__ = ["ALL_MODES", "MESSAGE_MODES", "MODE_CODES", "RULES", "TRIGGER_CONSTANTS",
           "TRIGGER_MODES", "TRIGGER_STATE", "TriggerDecision", "TriggerParams"]
