"""How a run ends: the status and reason vocabulary, defined once.

Every solver (the closed form, the batched kernels, the generic model solver,
the ODE path) writes these integer codes; results, tables and the command line
turn them into names and sentences from here. Nothing in this module is
compiled: kernels import the integer constants, which numba freezes.

Statuses
    ``synced``                     the speeds met (t_sync is the event time);
    ``not_synced_within_horizon``  not yet at the horizon (they meet later, or the later
                                   outcome is not decided);
    ``never_synchronizes``         they never meet, or a model outcome (a stall) ended the run;
    ``invalid``                    the row could not be run (its reason says why).

Reasons (why the run ended) carry a short name, an integer code and a sentence.
Codes 0-7 are those of the thesis's two-inertia model since before models were
generic (tables written before keep their meaning); codes from 8 on are the
generic solver's.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["SYNCED", "NOT_WITHIN_HORIZON", "NEVER", "INVALID", "STATUS_NAMES", "STATUS_TEXT", "STATUS_CODES",
           "Reason", "REASONS", "REASON_NAMES", "REASON_TEXT", "REASON_CODES", "status_code", "reason_code",
           "SPEEDS_MET", "MEETS_AFTER_HORIZON", "ENGINE_STALLS", "VEHICLE_STOPS", "GAP_GROWS", "SETTLE_APART",
           "INVALID_INPUT", "UNDECIDED_AFTER_HORIZON", "HORIZON_REACHED", "STEP_BUDGET", "EVENT_BUDGET",
           "TERMINAL_EVENT", "NON_FINITE"]

#: Status codes.
SYNCED, NOT_WITHIN_HORIZON, NEVER, INVALID = 0, 1, 2, 3

#: Status names, indexed by code.
STATUS_NAMES = ("synced", "not_synced_within_horizon", "never_synchronizes", "invalid")

#: One sentence per status, indexed by code.
STATUS_TEXT = (
    "the speeds met within the horizon",
    "the speeds had not met at the horizon",
    "the speeds never meet",
    "the run could not be made",
)

#: Status code by name.
STATUS_CODES = {name: code for code, name in enumerate(STATUS_NAMES)}


class Reason(NamedTuple):
    """One reason a run ended: integer code, short name, sentence, and the status it goes with."""

    code: int
    name: str
    text: str
    status: int


#: Every reason, indexed by code.
REASONS = (
    Reason(0, "speeds_met", "the speeds met", SYNCED),
    Reason(1, "meets_after_horizon", "the speeds meet only after the horizon", NOT_WITHIN_HORIZON),
    Reason(2, "engine_stalls", "the engine (gear side) stops before the speeds meet", NEVER),
    Reason(3, "vehicle_stops", "the vehicle (hub side) stops before the speeds meet", NEVER),
    Reason(4, "gap_grows", "the speed difference grows: the synchronizer cannot close it", NEVER),
    Reason(5, "settle_apart", "the speeds settle at different values and never meet", NEVER),
    Reason(6, "invalid_input", "invalid input", INVALID),
    Reason(7, "undecided_after_horizon",
           "the speeds had not met at the horizon (the force varies beyond it: the later outcome is not decided)",
           NOT_WITHIN_HORIZON),
    Reason(8, "horizon_reached",
           "the horizon was reached before any terminal event (the model does not decide the later outcome)",
           NOT_WITHIN_HORIZON),
    Reason(9, "step_budget", "the integration needed more steps than its budget (max_steps)", INVALID),
    Reason(10, "event_budget", "more events than the event budget (max_events): the model may chatter", INVALID),
    Reason(11, "terminal_event", "a terminal event of the model ended the run", NEVER),
    Reason(12, "non_finite", "the model's right-hand side gave NaN at every step size tried", INVALID),
)

(SPEEDS_MET, MEETS_AFTER_HORIZON, ENGINE_STALLS, VEHICLE_STOPS, GAP_GROWS, SETTLE_APART, INVALID_INPUT,
 UNDECIDED_AFTER_HORIZON, HORIZON_REACHED, STEP_BUDGET, EVENT_BUDGET, TERMINAL_EVENT, NON_FINITE) = range(len(REASONS))

#: Reason names and sentences, indexed by code.
REASON_NAMES = tuple(r.name for r in REASONS)
REASON_TEXT = tuple(r.text for r in REASONS)
#: Reason code by name.
REASON_CODES = {r.name: r.code for r in REASONS}


def status_code(status) -> int:
    """The code of a status given by name or code (raises InputError naming the allowed ones)."""
    if isinstance(status, str) and status in STATUS_CODES:
        return STATUS_CODES[status]
    if not isinstance(status, (bool, str)) and isinstance(status, int) and 0 <= status < len(STATUS_NAMES):
        return int(status)
    from .errors import InputError

    raise InputError(f"status = {status!r} is not a status; choose one of: {', '.join(STATUS_NAMES)}")


def reason_code(reason) -> int:
    """The code of a reason given by name or code (raises InputError naming the allowed ones)."""
    if isinstance(reason, str) and reason in REASON_CODES:
        return REASON_CODES[reason]
    if not isinstance(reason, (bool, str)) and isinstance(reason, int) and 0 <= reason < len(REASONS):
        return int(reason)
    from .errors import InputError

    raise InputError(f"reason = {reason!r} is not a reason; choose one of: {', '.join(REASON_NAMES)}")
